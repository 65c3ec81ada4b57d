"""Which way the goal lies along its shortest path: the target of the policy's goal-heading auxiliary loss (not in
the paper).

``goal_heading_code`` reads the privileged state a teacher gets (``teachers.PrivilegedState``) and names, of the 12
headings a 30 deg turn reaches, the one whose 0.25 m forward move (through navigable cells) ends lowest on the goal's
geodesic field: code k is k turn steps counter-clockwise (to the left) of the robot's heading, so 0 is straight on,
3 is a quarter turn left, 6 behind, 9 a quarter turn right. Code ``AT_GOAL`` (12) is a pose within
``teachers.SURE_SUCCESS_M`` of a goal viewpoint, where a STOP succeeds. Where no move lowers the field (boxed in),
the code is the straight bearing of the nearest viewpoint, rounded to a heading.

The goal is usually out of view, so the code is not a function of what the robot has seen; predicting it from the
transformer's state (``OVSegDT.goal_heading_head``, ``platform train --goal-heading-loss-coef``) asks the network to
keep where the goal was seen and to guess where an unseen one is likely, in features the actor shares.
The env puts it into ``info["goal_heading"]`` when its config asks (``EnvConfig.goal_heading``, with a teacher).
"""

import math

import numpy as np

from ovnav.nav.teachers import SURE_SUCCESS_M, PrivilegedState, forward_is_clear, nearest_viewpoint_m, wrap_rad
from ovnav.sim.actions import FORWARD_STEP_M, TURN_STEP_DEG

HEADINGS = int(round(360 / TURN_STEP_DEG))
"""Relative headings a turn step apart (12 of 30 deg)."""
AT_GOAL = HEADINGS
"""The code of a pose where a STOP succeeds."""
CODES = HEADINGS + 1


def goal_heading_code(state: PrivilegedState) -> int:
    """The goal's heading code in [0, ``CODES``) for the robot's pose in ``state`` (module docstring)."""
    if nearest_viewpoint_m(state) <= SURE_SUCCESS_M:
        return AT_GOAL
    x, y, yaw = state.pose
    field, grid = state.goal_field, state.grid
    here = field.at(x, y)
    best_value, best_k = here, None
    for k in range(HEADINGS):
        heading = yaw + math.radians(k * TURN_STEP_DEG)
        if not forward_is_clear(grid.navigable, grid, x, y, heading):
            continue
        value = field.at(x + FORWARD_STEP_M * math.cos(heading), y + FORWARD_STEP_M * math.sin(heading))
        if value < best_value:
            best_value, best_k = value, k
    if best_k is not None:
        return best_k
    d = state.viewpoints_xy_m - np.array([x, y])
    nearest = d[int(np.argmin((d * d).sum(axis=1)))]
    bearing_deg = math.degrees(wrap_rad(math.atan2(nearest[1], nearest[0]) - yaw))
    return int(round(bearing_deg / TURN_STEP_DEG)) % HEADINGS
