"""Wheel odometry from encoder ticks, with optional seeded slip and noise.

Dead reckoning of a differential drive: each update turns the two wheels' tick increments into a
travelled arc (midpoint integration). ``OdometryNoise`` corrupts the wheel travel the way real
odometry drifts: a per-wheel scale error drawn at every reset (slip and tyre wear; the robot believes
it went further or less far than it did) and Gaussian noise on every increment.
"""

import math
from dataclasses import dataclass

import numpy as np

from ovnav.errors import UserError
from ovnav.sim import robot


@dataclass(frozen=True)
class OdometryNoise:
    slip_std: float = 0.0
    """Std of each wheel's systematic travel scale error, drawn at reset (0.01 = 1 %)."""
    noise_std: float = 0.0
    """Std of the relative error of each wheel increment."""

    def __post_init__(self):
        for name in ("slip_std", "noise_std"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"OdometryNoise.{name} = {value}: give a finite std >= 0 (0.01 = 1 %)")


def parse_noise(text: str) -> OdometryNoise | None:
    """``"SLIP,NOISE"`` (e.g. ``"0.02,0.05"``: 2 % per-wheel scale error, 5 % per-increment noise) or ``"none"``."""
    if text.strip().lower() == "none":
        return None
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError("two values")
        return OdometryNoise(slip_std=float(parts[0]), noise_std=float(parts[1]))
    except ValueError as err:
        raise UserError(f"odometry noise {text!r}: give SLIP,NOISE, two stds >= 0 such as 0.02,0.05 "
                        f"(or none) ({err})") from None


def wrap_angle(angle_rad: float) -> float:
    """``angle_rad`` wrapped to [-pi, pi)."""
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi


class WheelOdometry:
    """Pose ``(x_m, y_m, yaw_rad)`` integrated from wheel ticks."""

    def __init__(self, noise: OdometryNoise | None = None, seed: int = 0):
        self.noise = noise or OdometryNoise()
        self._rng = np.random.default_rng(seed)
        self._metres_per_tick = 2 * math.pi * robot.WHEEL_RADIUS_M / robot.ENCODER_TICKS_PER_REV
        self.reset((0.0, 0.0, 0.0), (0, 0))

    def reseed(self, seed: int) -> None:
        """Draw the noise from a fresh generator seeded with ``seed`` from the next ``reset`` on."""
        self._rng = np.random.default_rng(seed)

    def reset(self, pose: tuple[float, float, float], ticks: tuple[int, int]) -> None:
        """Start at ``pose`` with the encoders at ``ticks`` (left, right)."""
        self.x_m, self.y_m, self.yaw_rad = (float(v) for v in pose)
        self._ticks = tuple(int(t) for t in ticks)
        self.v_mps = 0.0
        self.omega_radps = 0.0
        scale = 1.0 + self._rng.normal(0.0, self.noise.slip_std, 2) if self.noise.slip_std > 0 else np.ones(2)
        self._scale = (float(scale[0]) * self._metres_per_tick, float(scale[1]) * self._metres_per_tick)

    def pose(self) -> tuple[float, float, float]:
        return self.x_m, self.y_m, self.yaw_rad

    def get_state(self) -> dict:
        return {"pose": list(self.pose()), "ticks": list(self._ticks), "twist": [self.v_mps, self.omega_radps],
                "scale": list(self._scale), "rng": self._rng.bit_generator.state}

    def set_state(self, state: dict) -> None:
        self.x_m, self.y_m, self.yaw_rad = (float(v) for v in state["pose"])
        self._ticks = tuple(int(v) for v in state["ticks"])
        self.v_mps, self.omega_radps = (float(v) for v in state["twist"])
        self._scale = tuple(float(v) for v in state["scale"])
        self._rng.bit_generator.state = state["rng"]

    def update(self, ticks: tuple[int, int], dt_s: float) -> tuple[float, float, float]:
        """Integrate the encoders' new counts ``ticks`` (left, right) over ``dt_s``; returns the pose."""
        left_m = (ticks[0] - self._ticks[0]) * self._scale[0]
        right_m = (ticks[1] - self._ticks[1]) * self._scale[1]
        self._ticks = (int(ticks[0]), int(ticks[1]))
        if self.noise.noise_std > 0:
            error = self._rng.normal(0.0, self.noise.noise_std, 2)
            left_m *= 1.0 + float(error[0])
            right_m *= 1.0 + float(error[1])
        forward_m = (left_m + right_m) / 2
        turn_rad = (right_m - left_m) / robot.WHEEL_SEPARATION_M
        mid_yaw = self.yaw_rad + turn_rad / 2
        self.x_m += forward_m * math.cos(mid_yaw)
        self.y_m += forward_m * math.sin(mid_yaw)
        self.yaw_rad = wrap_angle(self.yaw_rad + turn_rad)
        self.v_mps = forward_m / dt_s
        self.omega_radps = turn_rad / dt_s
        return self.pose()
