"""The goal-heading code (``ovnav.nav.goal_heading``): relative to the robot's heading, towards the doorway of the
two-room scene from the far side of its dividing wall and on through it, "at the goal" on a viewpoint, the straight
bearing when boxed in, and the env's info carrying it beside the teacher's label when its config asks."""

import dataclasses
import math

import numpy as np
import pytest

from ovnav.nav.env import EnvConfig, ObjectNavEnv
from ovnav.nav.goal_heading import AT_GOAL, CODES, HEADINGS, goal_heading_code


@pytest.fixture
def vase_state(start_state):
    """The privileged state of the two-room episode whose goal is the vase at (2.4, -1.5) in the east room."""
    assert start_state.episode.goal_text == "vase"
    return start_state


def code_at(state, x_m: float, y_m: float, yaw_rad: float) -> int:
    return goal_heading_code(dataclasses.replace(state, pose=(x_m, y_m, yaw_rad)))


@pytest.mark.parametrize("yaw_deg, code", [(0, 3), (90, 0), (180, 9), (-90, 6)])
def test_behind_the_dividing_wall_the_code_points_north_to_the_doorway(vase_state, yaw_deg, code):
    # at (-1.0, -0.5) the wall at x = 0 blocks the way east; the doorway is at y 1.1-2.0, due north (absolute 90 deg)
    assert code_at(vase_state, -1.0, -0.5, math.radians(yaw_deg)) == code


@pytest.mark.parametrize("yaw_deg", [0, 90, 180, -90])
def test_the_code_turns_with_the_robot(vase_state, yaw_deg):
    # in the doorway's mouth the way on is 30 deg right of east (towards the vase, south-east through the doorway)
    absolute = code_at(vase_state, -0.5, 1.55, 0.0)
    assert absolute == HEADINGS - 1
    expected = (absolute - round(yaw_deg / 30)) % HEADINGS
    assert code_at(vase_state, -0.5, 1.55, math.radians(yaw_deg)) == expected


def test_past_the_doorway_it_heads_for_the_vase(vase_state):
    assert code_at(vase_state, 1.0, 1.55, 0.0) == 10  # 60 deg right of east: down towards (2.4, -1.5)


def test_on_a_viewpoint_the_code_is_at_goal(vase_state):
    x, y = vase_state.viewpoints_xy_m[0]
    assert code_at(vase_state, x, y, 1.0) == AT_GOAL == CODES - 1


def test_boxed_in_the_code_is_the_straight_bearing_of_the_nearest_viewpoint(vase_state):
    grid = dataclasses.replace(vase_state.grid, navigable=np.zeros_like(vase_state.grid.navigable))
    x, y, yaw = -0.5, 1.55, math.pi / 2
    code = goal_heading_code(dataclasses.replace(vase_state, grid=grid, pose=(x, y, yaw)))
    d = vase_state.viewpoints_xy_m - np.array([x, y])
    nx, ny = d[np.argmin(np.hypot(d[:, 0], d[:, 1]))]
    relative_deg = (math.degrees(math.atan2(ny, nx) - yaw) + 180) % 360 - 180
    assert code == round(relative_deg / 30) % HEADINGS
    assert code != code_at(vase_state, x, y, yaw)  # the path leaves 30 deg right of east, the bearing 60 deg


def test_env_info_carries_the_code_when_asked(two_rooms_episodes, embeddings):
    path, episodes = two_rooms_episodes
    env = ObjectNavEnv(EnvConfig(episodes=str(path), image_size_px=(45, 80), teacher="expert-scan-inner",
                                 goal_heading=True), episodes=episodes[:1], goal_embeddings=embeddings)
    try:
        _, info = env.reset(seed=0)
        codes = [info["goal_heading"]]
        for _ in range(5):
            _, _, _, _, info = env.step(info["teacher_action"])
            codes.append(info["goal_heading"])
            assert info["goal_heading"] == goal_heading_code(env.privileged_state())
        assert all(0 <= c < CODES for c in codes)
    finally:
        env.close()
    plain = ObjectNavEnv(EnvConfig(episodes=str(path), image_size_px=(45, 80), teacher="expert-scan-inner"),
                         episodes=episodes[:1], goal_embeddings=embeddings)
    try:  # not asked for: the step does not compute it
        _, info = plain.reset(seed=0)
        assert "teacher_action" in info and "goal_heading" not in info
    finally:
        plain.close()
