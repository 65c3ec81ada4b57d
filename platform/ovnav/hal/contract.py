"""The hardware contract every backend (sim, real, replay) implements, LeRobot style.

A ``Robot`` declares ``observation_features`` and ``action_features`` before it connects,
``connect()``/``disconnect()`` (also ``with robot:``), ``get_observation()`` returns a flat dict and
``send_action({"linear_mps", "angular_radps"})`` returns the twist actually sent after the safety
layer (speed limits, hazard back-off, watchdog). Beyond LeRobot: ``get_odometry()`` (the cheap part of
the observation, for closed-loop motion), ``now_s()`` and ``advance(duration_s)`` (robot time, which
the simulator runs only when asked). Cameras and lidars have a blocking ``read()`` and a
non-blocking ``read_latest(max_age_s)``. Backends are picked by name from ``BACKENDS``, a plain dict
of lazily imported classes.
"""

import importlib
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np

from ovnav.errors import UserError


@dataclass(frozen=True)
class Feature:
    """One entry of an observation or action: dtype, shape (``()`` for scalars) and a description with units."""

    dtype: str
    shape: tuple[int, ...]
    description: str = ""


ACTION_FEATURES: dict[str, Feature] = {
    "linear_mps": Feature("float32", (), "forward speed of base_link, m/s"),
    "angular_radps": Feature("float32", (), "yaw rate, rad/s, positive counter-clockwise"),
}

ODOMETRY_FEATURES: dict[str, Feature] = {
    "odom.x_m": Feature("float64", (), "odometry x in the odom frame"),
    "odom.y_m": Feature("float64", (), "odometry y in the odom frame"),
    "odom.yaw_rad": Feature("float64", (), "odometry heading"),
    "odom.linear_mps": Feature("float64", (), "measured forward speed"),
    "odom.angular_radps": Feature("float64", (), "measured yaw rate"),
    "hazard.bump": Feature("bool", (), "a bumper zone is pressed"),
    "hazard.cliff": Feature("bool", (), "a cliff sensor sees no floor"),
    "hazards": Feature("object", (), "tuple of (type, sensor name) of the current hazards"),
    "ir_intensity": Feature("int16", (7,), "front IR proximity readings, left to right"),
    "timestamp_s": Feature("float64", (), "time of the observation (monotonic on the robot, sim time in sim)"),
}


def camera_features(height_px: int, width_px: int, depth: bool) -> dict[str, Feature]:
    out = {"rgb": Feature("uint8", (height_px, width_px, 3), "left camera RGB")}
    if depth:
        out["depth_m"] = Feature("float32", (height_px, width_px), "depth along the optical axis, m (nan = none)")
    return out


LIDAR_FEATURES: dict[str, Feature] = {
    "lidar_points": Feature("float32", (-1, 4), "x, y, z (m, base_link) and intensity of the latest lidar frame"),
}


@dataclass(frozen=True)
class CameraFrame:
    rgb: np.ndarray
    """(H, W, 3) uint8."""
    depth_m: np.ndarray | None
    """(H, W) float32 or None."""
    timestamp_ns: int
    """Sensor time of the exposure."""
    received_s: float
    """``time.monotonic()`` when the frame reached the host."""


@dataclass(frozen=True)
class LidarFrame:
    points: np.ndarray
    """(N, 4) float32: x, y, z in metres and intensity (reflectivity), in the lidar's frame."""
    start_ns: int
    """Sensor time of the frame's first point."""
    received_s: float
    """``time.monotonic()`` when the frame was completed."""


class StaleSensor(TimeoutError):
    """``read_latest`` found no frame younger than ``max_age_s``."""


FrameT = TypeVar("FrameT")


class Sensor(ABC, Generic[FrameT]):
    """A streaming sensor: frames arrive in the background; ``read`` waits, ``read_latest`` does not."""

    @property
    @abstractmethod
    def last_received_s(self) -> float | None:
        """``time.monotonic()`` of the newest frame's arrival, None before the first."""

    @abstractmethod
    def connect(self) -> None: ...

    @abstractmethod
    def disconnect(self) -> None: ...

    @abstractmethod
    def read(self, timeout_s: float = 1.0) -> FrameT:
        """Block until the next (complete) frame."""

    @abstractmethod
    def read_latest(self, max_age_s: float) -> FrameT:
        """The newest frame without waiting; ``StaleSensor`` if it is older than ``max_age_s``."""


class Camera(Sensor[CameraFrame]):
    """An RGB(-D) camera (the ZED X on the robot)."""


class LidarSource(Sensor[LidarFrame]):
    """A lidar delivering complete frames (the MID-360's 100 ms frames)."""


def check_fresh(frame: Any, max_age_s: float, what: str) -> Any:
    if frame is None:
        raise StaleSensor(f"no {what} frame received yet")
    age_s = time.monotonic() - frame.received_s
    if age_s > max_age_s:
        raise StaleSensor(f"latest {what} frame is {age_s:.2f} s old (max {max_age_s:.2f} s)")
    return frame


class Robot(ABC):
    """A mobile base with sensors. Subclasses fill the abstract methods; ``send_action`` goes through safety."""

    name: str = "robot"
    guard: Any
    """The ``ovnav.hal.safety.SafetyGuard`` every ``send_action`` goes through."""
    control_period_s: float = 0.05
    """Period of closed-loop motion control (``ovnav.hal.motion``)."""

    @property
    @abstractmethod
    def observation_features(self) -> dict[str, Feature]: ...

    @property
    def action_features(self) -> dict[str, Feature]:
        return ACTION_FEATURES

    @property
    @abstractmethod
    def is_connected(self) -> bool: ...

    @abstractmethod
    def connect(self) -> None: ...

    @abstractmethod
    def disconnect(self) -> None:
        """Stop the base (a zero twist is sent) and release every device; safe to call twice."""

    @abstractmethod
    def get_observation(self) -> dict[str, Any]:
        """Everything: ``get_odometry()`` plus camera (``rgb``, ``depth_m``) and ``lidar_points``."""

    @abstractmethod
    def get_odometry(self) -> dict[str, Any]:
        """The cheap part of the observation (``ODOMETRY_FEATURES``), for closed-loop motion."""

    @abstractmethod
    def send_action(self, action: dict[str, float]) -> dict[str, float]:
        """Send a twist; returns the twist actually sent (after limits, hazard back-off, watchdog)."""

    def now_s(self) -> float:
        """Robot time: monotonic seconds on hardware, physics time in sim, log time in replay."""
        return time.monotonic()

    def advance(self, duration_s: float) -> None:
        """Let ``duration_s`` of robot time pass (sleep on hardware, physics in sim)."""
        time.sleep(max(0.0, duration_s))

    def __enter__(self) -> "Robot":
        self.connect()
        return self

    def __exit__(self, *exc) -> None:
        self.disconnect()


BACKENDS: dict[str, str] = {
    "sim": "ovnav.hal.sim_robot:SimRobot",
    "real": "ovnav.hal.real_robot:RealRobot",
    "replay": "ovnav.hal.replay_robot:ReplayRobot",
}
"""Backend name -> ``module:class``; only the chosen module is imported."""


def backend_class(name: str) -> type[Robot]:
    if name not in BACKENDS:
        raise UserError(f"unknown backend {name!r}; choose one of: {', '.join(BACKENDS)}")
    module_name, class_name = BACKENDS[name].split(":")
    return getattr(importlib.import_module(module_name), class_name)
