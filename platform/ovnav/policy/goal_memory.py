"""Where the goal has been seen: the memory behind the arrival STOP (``PolicyConfig.arrival_stop_m``; not in the paper).

A goal counts as reached within 0.25 m of one of its viewpoints, and viewpoints are the cells within about 1 m of the
object from which the camera sees it (``ovnav.nav.viewpoints``). On those cells the object is often out of the
frame: a low object passes below the view as the robot closes in, and the robot turns away while it searches. The
network's own STOP then rarely fires there (stage 35 on dev_unseen 0-39: 6 of 40 episodes spend 17-192 steps inside
the success radius without a STOP). ``GoalMemory`` keeps, in the odometry frame, every floor-plane point at which a
goal-mask pixel with a valid depth was seen, so the distance from the robot to the nearest of them stays known after
the goal has left the view; the arrival STOP ends the episode once it is at most ``arrival_stop_m``.

A pixel (row v, column u) of a W-wide frame with horizontal field of view ``hfov_deg`` and depth z along the
optical axis (the camera is level) lies z ahead of the camera and (u + 0.5 - W / 2) * z / f to its right,
f = (W / 2) / tan(hfov / 2); points are kept on a ``CELL_M`` grid.
"""

import math

import numpy as np

from ovnav.errors import UserError

CELL_M = 0.05
"""Grid on which the remembered goal points are kept (metres)."""


class GoalMemory:
    """The goal points seen so far in one episode, in the odometry frame (x, y metres)."""

    def __init__(self, hfov_deg: float):
        if not 0.0 < hfov_deg < 180.0:
            raise UserError(f"goal memory: horizontal field of view {hfov_deg} deg must lie in (0, 180)")
        self.tan_half_hfov = math.tan(math.radians(hfov_deg) / 2)
        self.cells = np.zeros((0, 2), np.int64)

    def reset(self) -> None:
        """Forget every point (a new episode)."""
        self.cells = np.zeros((0, 2), np.int64)

    def observe(self, depth_m: np.ndarray, mask: np.ndarray, x_m: float, y_m: float, yaw_rad: float) -> float:
        """Add the goal pixels of one frame, depth_m (H, W) metres (NaN, inf or <= 0 = none) and mask (H, W) 0/1
        registered to it, seen from the pose (x_m, y_m, yaw_rad); -> the horizontal distance in metres from
        (x_m, y_m) to the nearest point seen so far (inf while there is none)."""
        depth, goal = np.asarray(depth_m, np.float64), np.asarray(mask)
        if depth.shape != goal.shape or depth.ndim != 2:
            raise UserError(f"the depth image has shape {depth.shape} but the goal mask {goal.shape}; the arrival "
                            "STOP needs depth registered to the camera image (same size)")
        rows, cols = np.nonzero((goal > 0) & np.isfinite(depth) & (depth > 0))
        if len(rows):
            z = depth[rows, cols]
            width = depth.shape[1]
            right = (cols + 0.5 - width / 2) * z * self.tan_half_hfov / (width / 2)
            cos, sin = math.cos(yaw_rad), math.sin(yaw_rad)
            points = np.stack([x_m + z * cos + right * sin, y_m + z * sin - right * cos], axis=1)
            self.cells = np.unique(np.concatenate([self.cells, np.round(points / CELL_M).astype(np.int64)]), axis=0)
        return self.nearest_m(x_m, y_m)

    @property
    def points_m(self) -> np.ndarray:
        """(N, 2) float: the remembered points (x, y metres, on the ``CELL_M`` grid)."""
        return self.cells * CELL_M

    def nearest_m(self, x_m: float, y_m: float) -> float:
        """Horizontal distance from (x_m, y_m) to the nearest remembered goal point (inf when there is none)."""
        if not len(self.cells):
            return math.inf
        d = self.cells * CELL_M - np.array([x_m, y_m])
        return float(np.sqrt((d * d).sum(axis=1)).min())
