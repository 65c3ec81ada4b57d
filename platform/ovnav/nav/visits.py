"""Where the robot has been this episode, from odometry alone: two bits a policy can read (not in the paper).

``VisitMemory.observe(x_m, y_m, yaw_rad)`` once per step, in the odometry frame (or ``visit_code`` of a pose
after the episode's earlier positions), returns a code in
``range(CODES)``: bit 0 (``HERE``) when the robot stands within ``VISIT_RADIUS_M`` of where it stood more than
``RETURN_PATH_M`` of driving ago (it is back somewhere, not just turning on the spot), bit 1 (``AHEAD``) when the point
``AHEAD_M`` in front of it lies within ``VISIT_RADIUS_M`` of any earlier position (it faces where it came from).
A student that sees no map loops through rooms it has explored; these bits tell it so. Only differences of
positions count, so the odometry frame's origin and the Create 3's slow drift do not matter.
"""

import math

import numpy as np

from ovnav.sim.actions import FORWARD_STEP_M

VISIT_RADIUS_M = 0.3
"""A position this close to an earlier one counts as visited (a little more than one forward step)."""
RETURN_PATH_M = 4 * FORWARD_STEP_M
"""Positions fewer metres of driving back do not make ``HERE``: turning on the spot or stepping off is no return."""
AHEAD_M = 3 * FORWARD_STEP_M
"""How far in front of the robot ``AHEAD`` looks (three forward moves)."""
HERE, AHEAD = 1, 2
CODES = 4


def visit_code(earlier_xy_m, x_m: float, y_m: float, yaw_rad: float) -> int:
    """The code (``HERE`` | ``AHEAD`` bits) of the pose (x_m, y_m, yaw_rad) after the episode's ``earlier_xy_m``
    ((N, 2) positions in the same frame, oldest first, one per step, this one not among them)."""
    past = np.asarray(earlier_xy_m, dtype=np.float64).reshape(-1, 2)
    if not len(past):
        return 0
    code = 0
    path = np.concatenate([np.hypot(*np.diff(past, axis=0).T), [math.hypot(x_m - past[-1, 0], y_m - past[-1, 1])]])
    driven_since_m = np.cumsum(path[::-1])[::-1]  # (N,) metres driven from each earlier position to this one
    old = past[driven_since_m > RETURN_PATH_M]
    if len(old) and _nearest_m(old, x_m, y_m) <= VISIT_RADIUS_M:
        code |= HERE
    if _nearest_m(past, x_m + AHEAD_M * math.cos(yaw_rad), y_m + AHEAD_M * math.sin(yaw_rad)) <= VISIT_RADIUS_M:
        code |= AHEAD
    return code


class VisitMemory:
    """The positions of one episode and the ``visit_code`` of each new pose (for a policy fed odometry)."""

    def __init__(self) -> None:
        self._xy_m: list[tuple[float, float]] = []

    def reset(self) -> None:
        """Forget the episode (call before its first ``observe``)."""
        self._xy_m = []

    def observe(self, x_m: float, y_m: float, yaw_rad: float) -> int:
        """The code of this pose against the earlier ones, then remember it."""
        code = visit_code(self._xy_m, x_m, y_m, yaw_rad)
        self._xy_m.append((float(x_m), float(y_m)))
        return code


def _nearest_m(xy_m: np.ndarray, x_m: float, y_m: float) -> float:
    d = xy_m - np.array([x_m, y_m])
    return float(np.sqrt((d * d).sum(axis=1)).min())
