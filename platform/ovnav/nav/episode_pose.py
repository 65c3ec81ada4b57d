"""Where the robot is relative to where its episode began: Habitat's GPS and compass, from odometry (not in the paper).

``start_frame_pose`` turns an odometry pose (the simulator's true pose, the Create 3's ``/odom`` on the robot)
into (forward_m, left_m, heading_rad) against the episode's first pose; ``EpisodePose`` keeps that first pose
for one robot. The env's observation carries it as ``episode_pose`` (``ovnav.nav.env``); the navigator
computes it from the odometry keys (``ovnav.policy.navigator``), so a policy that reads it
(``PolicyConfig.pose_input``, ``ovnav.policy.pose_input``) runs on every backend that has odometry.
Only the odometry frame's differences count, so its origin does not matter; the Create 3's slow drift does.
"""

import numpy as np

from ovnav.sim.odometry import wrap_angle


def start_frame_pose(start_xy_yaw: tuple[float, float, float], xy_yaw: tuple[float, float, float]) -> np.ndarray:
    """Odometry poses (x_m, y_m, yaw_rad) of the episode's start and of now -> (3,) float32
    [forward_m, left_m, heading_rad]: now in the start pose's frame (x ahead, y to the left, heading in [-pi, pi))."""
    x0, y0, yaw0 = (float(v) for v in start_xy_yaw)
    x, y, yaw = (float(v) for v in xy_yaw)
    dx, dy = x - x0, y - y0
    c, s = np.cos(yaw0), np.sin(yaw0)
    return np.array([c * dx + s * dy, -s * dx + c * dy, wrap_angle(yaw - yaw0)], np.float32)


class EpisodePose:
    """One robot's pose in its episode's start frame: the first pose ``observe``d after ``reset`` is the origin."""

    def __init__(self) -> None:
        self.start_xy_yaw: tuple[float, float, float] | None = None
        """The episode's first odometry pose (x_m, y_m, yaw_rad); None until one is observed."""

    def reset(self) -> None:
        """A new episode: the next observed pose becomes its origin."""
        self.start_xy_yaw = None

    def observe(self, x_m: float, y_m: float, yaw_rad: float) -> np.ndarray:
        """This step's odometry pose -> (3,) float32 [forward_m, left_m, heading_rad] (``start_frame_pose``)."""
        if self.start_xy_yaw is None:
            self.start_xy_yaw = (float(x_m), float(y_m), float(yaw_rad))
        return start_frame_pose(self.start_xy_yaw, (x_m, y_m, yaw_rad))
