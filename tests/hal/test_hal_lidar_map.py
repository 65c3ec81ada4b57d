"""The on-robot occupancy picture from lidar frames and odometry."""

import numpy as np

from ovnav.hal.fakes.mid360_sender import Mid360Sender
from ovnav.hal.lidar_map import LidarMap, OBSTACLE_RGB


def test_walls_of_a_room_become_obstacles_in_the_odom_frame():
    sender = Mid360Sender(discovery_port=0, command_port=0, room_half_m=2.0, lidar_height_m=0.35)
    try:
        points = sender.scan_points(20000).astype(np.float32)
    finally:
        sender.stop()
    cloud = np.concatenate([points, np.zeros((len(points), 1), np.float32)], axis=1)
    cloud[:, 2] += 0.35  # lidar frame -> base_link (floor at z = 0)
    grid = LidarMap(resolution_m=0.05, size_m=10.0)
    grid.add(cloud, (1.0, 0.5, 0.0))  # the robot stands at (1, 0.5) in odom: walls at x = -1 .. 3, y = -1.5 .. 2.5
    obstacles = grid.hits >= 2
    rows, cols = np.nonzero(obstacles)
    xs = grid.origin_m + (cols + 0.5) * grid.resolution_m
    ys = grid.origin_m + (rows + 0.5) * grid.resolution_m
    on_wall = (np.abs(xs - 3.0) < 0.1) | (np.abs(xs + 1.0) < 0.1) | (np.abs(ys - 2.5) < 0.1) | (np.abs(ys + 1.5) < 0.1)
    assert obstacles.sum() > 200 and on_wall.mean() > 0.95
    col, row = (np.array([1.0, 0.5]) - grid.origin_m) // grid.resolution_m
    assert grid.seen[int(row), int(col)] and not obstacles[int(row), int(col)]
    picture = grid.picture([(0.5, 0.5, 0.0), (1.0, 0.5, 0.0)])
    assert picture.ndim == 3 and (picture == OBSTACLE_RGB).all(axis=2).any()
