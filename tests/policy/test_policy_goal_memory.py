"""The arrival STOP's goal memory: where a goal pixel with a depth lies on the floor plane, and how far the robot is
from the nearest point it has seen."""

import math

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.policy.goal_memory import GoalMemory


def test_a_goal_pixel_lands_ahead_and_to_the_right_where_its_depth_and_column_say():
    memory = GoalMemory(hfov_deg=90.0)  # focal length = half the width: 2 px of a 4-px-wide frame
    depth = np.full((2, 4), np.nan)
    depth[1, 3] = 2.0  # the right-most column, 1.5 px right of the centre: 1.5 m right at 2 m ahead
    mask = np.zeros((2, 4), np.uint8)
    mask[1, 3] = 1
    # heading +y: ahead is +y, the right is +x, so the point is (1 + 1.5, 2 + 2)
    assert memory.observe(depth, mask, 1.0, 2.0, math.pi / 2) == pytest.approx(2.5)
    assert memory.nearest_m(2.5, 3.5) == pytest.approx(0.5)
    # the goal out of view: the point stays where it was seen
    assert memory.observe(depth, np.zeros_like(mask), 2.5, 3.0, 0.0) == pytest.approx(1.0)
    memory.reset()
    assert memory.nearest_m(2.5, 3.0) == math.inf


def test_pixels_without_a_valid_depth_or_outside_the_mask_are_not_remembered():
    memory = GoalMemory(hfov_deg=42.0)
    depth = np.array([[np.nan, np.inf, 0.0, 3.0]])
    assert memory.observe(depth, np.array([[1, 1, 1, 0]]), 0.0, 0.0, 0.0) == math.inf
    right_m = 1.5 * 3.0 * math.tan(math.radians(21.0)) / 2  # 1.5 px right of the centre of a 4-px-wide frame
    assert memory.observe(depth, np.array([[1, 1, 1, 1]]), 0.0, 0.0, 0.0) == pytest.approx(math.hypot(3.0, right_m),
                                                                                           abs=0.04)


def test_a_depth_image_of_another_size_than_the_mask_is_refused():
    with pytest.raises(UserError, match="registered to the camera image"):
        GoalMemory(42.0).observe(np.ones((4, 4)), np.ones((2, 4)), 0.0, 0.0, 0.0)
    with pytest.raises(UserError, match="field of view"):
        GoalMemory(180.0)
