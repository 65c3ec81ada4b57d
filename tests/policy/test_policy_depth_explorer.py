"""The depth explorer: the map it builds from a depth image and odometry, and the moves it plans to the nearest
frontier."""

import math

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.policy.depth_explorer import BLOCKED, FREE, UNKNOWN, DepthExplorer
from ovnav.sim.actions import Action

HFOV_DEG, CAMERA_M = 42.0, 1.31


def wall_depth(wall_m: float, width_px: int = 90, height_px: int = 160) -> np.ndarray:
    """(H, W) depth along the optical axis of a level camera CAMERA_M above a floor, facing a wall wall_m ahead."""
    focal = (width_px / 2) / math.tan(math.radians(HFOV_DEG) / 2)
    down = (np.arange(height_px) + 0.5 - height_px / 2) / focal
    floor_m = np.where(down > 0, CAMERA_M / np.maximum(down, 1e-9), np.inf)
    return np.repeat(np.minimum(floor_m, wall_m)[:, None], width_px, axis=1)


def state_at(explorer: DepthExplorer, x_m: float, y_m: float) -> int:
    return int(explorer.grid[explorer.cell(x_m, y_m)])


def test_a_wall_ahead_blocks_its_cells_and_the_floor_before_it_becomes_free():
    explorer = DepthExplorer(HFOV_DEG, CAMERA_M)
    explorer.observe(wall_depth(2.0), 1.0, 2.0, math.pi / 2)  # at (1, 2) facing +y: the wall is the line y = 4
    assert state_at(explorer, 1.0, 4.05) == BLOCKED
    assert state_at(explorer, 1.0 + 0.7, 4.05) == BLOCKED  # tan(21 deg) * 2 m = 0.77 m to either side
    assert state_at(explorer, 1.0 - 0.7, 4.05) == BLOCKED
    for ahead_m in (0.5, 1.0, 1.5, 1.85):
        assert state_at(explorer, 1.0, 2.0 + ahead_m) == FREE
    assert state_at(explorer, 1.0, 2.0) == FREE  # under the robot
    assert state_at(explorer, 1.0, 1.0) == UNKNOWN  # behind it
    assert state_at(explorer, 2.0, 3.0) == UNKNOWN  # outside the field of view
    assert state_at(explorer, 1.0, 4.5) == UNKNOWN  # behind the wall
    explorer.reset()
    assert explorer.origin_m is None and not explorer.grid.any()


def test_points_above_the_obstacle_band_and_beyond_the_range_do_not_block():
    explorer = DepthExplorer(HFOV_DEG, CAMERA_M)
    depth = wall_depth(6.0)  # a wall beyond the mapped range
    depth[:5] = 1.0  # a shelf edge 1 m ahead, high in the frame: more than 1.6 m above the floor
    explorer.observe(depth, 0.0, 0.0, 0.0)
    assert not (explorer.grid == BLOCKED).any()
    assert state_at(explorer, 3.5, 0.0) == FREE


def corridor(explorer: DepthExplorer, length_m: float) -> None:
    """A known corridor 1 m wide from (0, 0) along +y, walls at x = -0.5 and 0.5, unknown from y = length_m on."""
    explorer.observe(np.full((4, 4), np.nan), 0.0, 0.0, 0.0)  # sets the origin at (0, 0)
    for x10 in range(-5, 6):
        for y10 in range(-5, int(length_m * 10)):
            value = BLOCKED if abs(x10) == 5 or y10 == -5 else FREE
            explorer.grid[explorer.cell(x10 / 10 + 0.05, y10 / 10 + 0.05)] = value


def test_the_robot_turns_towards_the_open_end_of_a_corridor_then_drives_along_it():
    explorer = DepthExplorer(HFOV_DEG, CAMERA_M)
    corridor(explorer, 3.0)
    assert explorer.action(0.0, 0.0, 0.0) == Action.TURN_LEFT  # facing +x, the open end is to the left
    assert explorer.action(0.0, 0.0, -math.pi / 2) in (Action.TURN_LEFT, Action.TURN_RIGHT)
    assert explorer.action(0.0, 0.0, math.pi / 2) == Action.MOVE_FORWARD
    row, col = explorer.target
    assert row == explorer.cell(0.0, 2.95)[0]  # the frontier: the last known row before the unknown


def test_a_blocked_forward_move_is_not_tried_again_from_the_same_pose():
    explorer = DepthExplorer(HFOV_DEG, CAMERA_M)
    corridor(explorer, 3.0)
    assert explorer.action(0.0, 0.0, math.pi / 2) == Action.MOVE_FORWARD
    explorer.observe(np.full((4, 4), np.nan), 0.0, 0.0, math.pi / 2, bumped=True)
    assert state_at(explorer, 0.0, 0.25) == BLOCKED
    assert explorer.action(0.0, 0.0, math.pi / 2) != Action.MOVE_FORWARD


def test_with_no_frontier_left_the_explorer_hands_back():
    explorer = DepthExplorer(HFOV_DEG, CAMERA_M)
    corridor(explorer, 3.0)
    for x10 in range(-5, 6):
        explorer.grid[explorer.cell(x10 / 10 + 0.05, 3.05)] = BLOCKED  # the corridor's end closed
    assert explorer.action(0.0, 0.0, math.pi / 2) is None
    assert DepthExplorer(HFOV_DEG, CAMERA_M).action(0.0, 0.0, 0.0) is None  # nothing observed yet
    for x_m in (-0.05, 0.05, 0.15):
        explorer.grid[explorer.cell(x_m, 3.05)] = UNKNOWN  # a gap in the end wall
    assert explorer.action(0.0, 0.0, math.pi / 2) is not None
    assert explorer.action(20.0, 0.0, math.pi / 2) is None  # off the map: 30 m square about the first pose


def test_bad_camera_geometry_and_depth_shapes_are_refused():
    with pytest.raises(UserError, match="field of view"):
        DepthExplorer(0.0, CAMERA_M)
    with pytest.raises(UserError, match="camera height"):
        DepthExplorer(HFOV_DEG, 3.0)
    with pytest.raises(UserError, match=r"\(H, W\) depth"):
        DepthExplorer(HFOV_DEG, CAMERA_M).observe(np.ones((2, 3, 4)), 0.0, 0.0, 0.0)


def test_the_approach_heads_for_where_the_goal_was_seen_and_stops_heading_there_once_near():
    explorer = DepthExplorer(HFOV_DEG, CAMERA_M)
    corridor(explorer, 3.0)
    goal_xy = np.array([[0.0, 2.5], [0.1, 2.55]])  # seen at the corridor's far end
    assert explorer.action(0.0, 0.0, math.pi / 2) == Action.MOVE_FORWARD
    assert explorer.approach(goal_xy, 0.0, 0.0, math.pi / 2) == Action.MOVE_FORWARD
    assert explorer.approach(goal_xy, 0.0, 0.0, 0.0) == Action.TURN_LEFT
    assert explorer.approach(goal_xy, 0.0, 0.0, math.pi) == Action.TURN_RIGHT
    assert explorer.approach(goal_xy, 0.0, 2.0, math.pi / 2) is None  # within 0.8 m already: nothing lower
    assert explorer.approach(np.zeros((0, 2)), 0.0, 0.0, math.pi / 2) is None
    assert explorer.approach(np.array([[9.0, 9.0]]), 0.0, 0.0, math.pi / 2) is None  # not on the known map
