"""Discrete navigation actions executed closed-loop on odometry, as on the real Create 3.

``MOVE_FORWARD`` drives ``FORWARD_STEP_M`` along the heading it started with and ``TURN_LEFT`` /
``TURN_RIGHT`` turn ``TURN_STEP_DEG`` in place. Each follows a speed profile that respects the base
controller's limits (speed ramps down as ``sqrt(2 a d)`` toward the goal), measures its progress on the
odometry every control tick, and ends early when it is blocked: a forward move stops at once when the
bumper is pressed (contact ahead), and a move that makes no progress for ``stall_window_s`` stops too.
A blocked move is a collision; the robot never slides along the obstacle. Turns ignore the bumper
(the round robot turns in place against a wall) and end early only when they stall.

The loop talks to a ``MotionBase``: the simulator implements it, and so can a real robot's HAL.
"""

import math
from dataclasses import dataclass
from typing import Protocol

from ovnav.sim import robot
from ovnav.sim.actions import FORWARD_STEP_M, TURN_STEP_DEG, Action
from ovnav.sim.odometry import wrap_angle


@dataclass(frozen=True)
class ActionResult:
    collided: bool
    """The move was blocked (bump or no progress) and ended early."""
    moved_m: float
    """Distance travelled along the start heading, by odometry (negative when pushed back)."""
    turned_deg: float
    """Heading change by odometry, counter-clockwise positive."""
    duration_s: float
    """Robot time the action took."""
    bumped: bool = False
    """A MOVE_FORWARD that was blocked: what the policy's bump input reports at the next step."""


@dataclass(frozen=True)
class MotionConfig:
    forward_m: float = FORWARD_STEP_M
    turn_deg: float = TURN_STEP_DEG
    max_speed_mps: float = robot.MAX_SPEED_MPS
    max_angular_speed_radps: float = robot.MAX_ANGULAR_SPEED_RADPS
    profile_accel_mps2: float = 0.8 * robot.MAX_ACCEL_MPS2
    """Deceleration the profile plans with: below the controller's limit, so the wheels keep up."""
    profile_angular_accel_radps2: float = 0.8 * robot.MAX_ANGULAR_ACCEL_RADPS2
    min_speed_mps: float = 0.01
    """Creep speed that finishes a move (the profile would otherwise approach the goal forever)."""
    min_angular_speed_radps: float = 0.05
    distance_tolerance_m: float = 0.001
    angle_tolerance_deg: float = 0.1
    lead_periods: float = 1.0
    """The profile aims this many control periods ahead of the measured progress (actuation lag)."""
    heading_gain_per_s: float = 4.0
    """Yaw-rate correction per radian of heading error while driving forward."""
    stall_window_s: float = 0.5
    stall_progress_m: float = 0.005
    """A forward move that gains less than this over ``stall_window_s`` (or is pushed back) is blocked."""
    stall_progress_deg: float = 1.0
    max_duration_s: float = 5.0
    settle_speed_mps: float = 0.002
    """The action ends once odometry says the robot has (nearly) stopped."""
    settle_max_s: float = 0.3


class MotionBase(Protocol):
    """What the action loop needs from a robot (simulated or real)."""

    control_period_s: float

    def odometry_pose(self) -> tuple[float, float, float]:
        """``(x_m, y_m, yaw_rad)`` in the odometry frame."""

    def odometry_speed(self) -> tuple[float, float]:
        """``(v_mps, omega_radps)`` measured over the last control period."""

    def drive(self, v_mps: float, omega_radps: float) -> bool:
        """Command a twist for one control period and wait it out; True when blocked ahead (bumper)."""

    def halt(self) -> None:
        """Stop at once (bump reflex)."""

    def bumper_pressed(self) -> bool:
        """Whether the robot is blocked ahead now (front bumper pressed)."""

    def now_s(self) -> float:
        """Robot time."""


def _forward_speed(remaining_m: float, config: MotionConfig) -> float:
    speed = math.sqrt(2 * config.profile_accel_mps2 * abs(remaining_m))
    return math.copysign(max(config.min_speed_mps, min(config.max_speed_mps, speed)), remaining_m)


def _turn_speed(remaining_rad: float, config: MotionConfig) -> float:
    speed = math.sqrt(2 * config.profile_angular_accel_radps2 * abs(remaining_rad))
    speed = max(config.min_angular_speed_radps, min(config.max_angular_speed_radps, speed))
    return math.copysign(speed, remaining_rad)


def _settle(base: MotionBase, config: MotionConfig, stop_on_bump: bool) -> bool:
    """Command zero until the robot stands; True if it bumped meanwhile (when ``stop_on_bump``)."""
    for _ in range(max(1, round(config.settle_max_s / base.control_period_s))):
        if base.drive(0.0, 0.0) and stop_on_bump:
            base.halt()
            return True
        v_mps, omega_radps = base.odometry_speed()
        if abs(v_mps) + abs(omega_radps) * robot.WHEEL_SEPARATION_M / 2 < config.settle_speed_mps:
            return False
    return False


def execute(base: MotionBase, action: Action, config: MotionConfig = MotionConfig()) -> ActionResult:
    """Run one motion action (``MOVE_FORWARD``, ``TURN_LEFT``, ``TURN_RIGHT``) to completion.

    ``STOP`` halts the base and returns at once. Camera tilt is not motion: the caller handles it.
    """
    start_s = base.now_s()
    x0, y0, yaw0 = base.odometry_pose()
    cos0, sin0 = math.cos(yaw0), math.sin(yaw0)
    period_s = base.control_period_s
    stall_ticks = max(1, round(config.stall_window_s / period_s))
    if action == Action.STOP:
        base.halt()
        return ActionResult(False, 0.0, 0.0, 0.0)
    if action == Action.MOVE_FORWARD:
        if base.bumper_pressed():
            base.halt()
            return ActionResult(True, 0.0, 0.0, base.now_s() - start_s, bumped=True)
        goal = config.forward_m
        tolerance, stall_progress = config.distance_tolerance_m, config.stall_progress_m
    elif action in (Action.TURN_LEFT, Action.TURN_RIGHT):
        sign = 1.0 if action == Action.TURN_LEFT else -1.0
        goal = sign * math.radians(config.turn_deg)
        tolerance, stall_progress = math.radians(config.angle_tolerance_deg), math.radians(config.stall_progress_deg)
    else:
        raise ValueError(f"execute() runs motion actions only, not {action!r}")

    forward = action == Action.MOVE_FORWARD
    direction = math.copysign(1.0, goal)

    def progress() -> float:
        x, y, yaw = base.odometry_pose()
        if forward:
            return (x - x0) * cos0 + (y - y0) * sin0
        return wrap_angle(yaw - yaw0)

    history = [0.0]
    blocked = False
    for _ in range(round(config.max_duration_s / period_s)):
        remaining = goal - history[-1]
        if abs(remaining) <= tolerance:
            break
        # Aim one control period ahead: the command takes that long to act.
        v_mps, omega_radps = base.odometry_speed()
        remaining -= (v_mps if forward else omega_radps) * period_s * config.lead_periods
        if forward:
            heading_error = wrap_angle(yaw0 - base.odometry_pose()[2])
            command = (_forward_speed(remaining, config), config.heading_gain_per_s * heading_error)
        else:
            command = (0.0, _turn_speed(remaining, config))
        if base.drive(*command) and forward:
            base.halt()
            blocked = True
            break
        history.append(progress())
        if len(history) > stall_ticks and direction * (history[-1] - history[-1 - stall_ticks]) < stall_progress:
            base.halt()
            blocked = True
            break
    blocked = _settle(base, config, stop_on_bump=forward) or blocked
    x, y, yaw = base.odometry_pose()
    return ActionResult(
        collided=blocked,
        moved_m=(x - x0) * cos0 + (y - y0) * sin0,
        turned_deg=math.degrees(wrap_angle(yaw - yaw0)),
        duration_s=base.now_s() - start_s,
        bumped=blocked and forward,
    )
