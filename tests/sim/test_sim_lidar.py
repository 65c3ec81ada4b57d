"""The simulated Livox MID-360: field of view, a pattern that does not repeat, ~20k points per frame,
ranges against known walls, no hits on the robot itself, seeded determinism."""

import math

import numpy as np
import pytest

from ovnav.sim import robot
from ovnav.sim.lidar import Mid360Config, scan_directions
from ovnav.sim.world import World

ROOM_SCENE = """<mujoco>
  <worldbody>
    <light pos="0 0 2.5"/>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <geom name="ceiling" type="box" size="3 3 0.05" pos="0 0 2.55"/>
    <geom name="front" type="box" size="0.05 3 1.3" pos="{front} 0 1.3" rgba="1 1 1 1"/>
    <geom name="back" type="box" size="0.05 3 1.3" pos="-3.05 0 1.3"/>
    <geom name="left" type="box" size="3 0.05 1.3" pos="0 3.05 1.3"/>
    <geom name="right" type="box" size="3 0.05 1.3" pos="0 -3.05 1.3"/>
  </worldbody>
</mujoco>"""
FRONT_FACE_X_M = 2.0


@pytest.fixture(scope="module")
def room(tmp_path_factory) -> World:
    path = tmp_path_factory.mktemp("lidar") / "room.xml"
    path.write_text(ROOM_SCENE.format(front=FRONT_FACE_X_M + 0.05))
    return World(path, seed=5)


def test_pattern_covers_the_field_of_view():
    config = Mid360Config()
    directions = scan_directions(0, config.points_per_frame, config)
    assert directions.shape == (20_000, 3)
    assert np.linalg.norm(directions, axis=1) == pytest.approx(1.0)
    elevation = np.degrees(np.arcsin(directions[:, 2]))
    assert elevation.min() == pytest.approx(-7.0, abs=0.1)
    assert elevation.max() == pytest.approx(52.0, abs=0.1)
    azimuth = np.degrees(np.arctan2(directions[:, 1], directions[:, 0]))
    counts, _ = np.histogram(azimuth, bins=36, range=(-180, 180))
    assert counts.min() > 0.9 * counts.mean(), "azimuth is covered evenly"


def test_pattern_never_repeats():
    config = Mid360Config(points_per_frame=2000)
    first, second = scan_directions(0, 2000, config), scan_directions(2000, 2000, config)
    closest = np.min(np.linalg.norm(first[:, None, :] - second[None, :, :], axis=2), axis=1)
    assert closest.min() > 1e-6


def test_closed_room_returns_a_full_frame_in_the_lidar_frame(room):
    room.reset(0.0, 0.0, 0.0)
    points = room.lidar_points()
    assert points.dtype == np.float32 and points.shape[1] == 4
    assert points.shape[0] == 20_000, "every ray hits a wall, the floor or the ceiling"
    ranges = np.linalg.norm(points[:, :3], axis=1)
    assert ranges.min() > 0.5, "the robot's own hull and mast are not in the cloud"
    elevation = np.degrees(np.arcsin(points[:, 2] / ranges))
    assert -7.01 <= elevation.min() and elevation.max() <= 52.01
    assert 0 <= points[:, 3].min() and points[:, 3].max() <= 255


def test_front_wall_distance(room):
    room.reset(0.0, 0.0, 0.0)
    lidar_x = room.data.site(robot.LIDAR_SITE).xpos[0]
    points = room.lidar_points()
    ahead = points[(np.abs(points[:, 1]) < 0.5) & (points[:, 0] > 1.0) & (points[:, 2] < 1.0)]
    assert len(ahead) > 50
    assert ahead[:, 0] == pytest.approx(FRONT_FACE_X_M - lidar_x, abs=1e-3)


def test_cloud_turns_with_the_robot(room):
    room.reset(0.0, 0.0, math.pi / 2)
    points = room.lidar_points()
    right = points[(np.abs(points[:, 0]) < 0.5) & (points[:, 1] < -1.0) & (points[:, 2] < 1.0)]
    lidar_x = room.data.site(robot.LIDAR_SITE).xpos[0]
    assert -right[:, 1] == pytest.approx(FRONT_FACE_X_M - lidar_x, abs=1e-3), "the front wall is now on the right"


def test_frames_differ_and_are_seeded(room):
    room.reset(0.0, 0.0, 0.0)
    first, second = room.lidar_points(), room.lidar_points()
    assert not np.array_equal(first[:100], second[:100])
    room.reset(0.0, 0.0, 0.0)
    assert np.array_equal(room.lidar_points(), first)
