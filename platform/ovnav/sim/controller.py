"""The Create 3 base controller: body-twist commands with the real robot's limits and timeout.

A command ``(v, omega)`` is clamped to the speed limits; the executed twist moves toward it no faster
than the acceleration limits allow, and falls back to zero (decelerating at those limits) when no new
command arrives within the timeout, as the robot does when ``/cmd_vel`` stops. ``halt`` is the bump
reflex: a hard stop at the (higher) halt deceleration. Pure Python: the
simulator and the robot's own HAL share it.
"""

from dataclasses import dataclass

from ovnav.sim import robot


_TIME_EPS_S = 1e-9
"""Times are sums of float periods: compare with this slack."""


@dataclass(frozen=True)
class TwistLimits:
    max_speed_mps: float = robot.MAX_SPEED_MPS
    max_angular_speed_radps: float = robot.MAX_ANGULAR_SPEED_RADPS
    max_accel_mps2: float = robot.MAX_ACCEL_MPS2
    max_angular_accel_radps2: float = robot.MAX_ANGULAR_ACCEL_RADPS2
    timeout_s: float = robot.CMD_TIMEOUT_S
    """A command older than this is replaced by zero."""
    halt_decel_mps2: float = robot.HALT_DECEL_MPS2
    """Deceleration of an emergency stop (``halt``: the bump reflex)."""
    halt_angular_decel_radps2: float = robot.HALT_ANGULAR_DECEL_RADPS2


def _clamp(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


def _toward(current: float, target: float, max_change: float) -> float:
    return current + _clamp(target - current, max_change)


class TwistController:
    """Turns timed twist commands into the acceleration-limited twist the wheels execute."""

    def __init__(self, limits: TwistLimits = TwistLimits()):
        self.limits = limits
        self.reset()

    def reset(self) -> None:
        """Forget the command and stand still."""
        self.target = (0.0, 0.0)
        self.current = (0.0, 0.0)
        self.halting = False
        self._command_time_s = float("-inf")

    def get_state(self) -> dict:
        return {"target": list(self.target), "current": list(self.current), "halting": self.halting,
                "command_time_s": self._command_time_s}

    def set_state(self, state: dict) -> None:
        self.target = tuple(float(v) for v in state["target"])
        self.current = tuple(float(v) for v in state["current"])
        self.halting = bool(state["halting"])
        self._command_time_s = float(state["command_time_s"])

    def command(self, v_mps: float, omega_radps: float, now_s: float) -> tuple[float, float]:
        """Accept a new command at time ``now_s``; returns the command after clamping. During a
        ``halt`` the command waits until the base has stopped."""
        self.target = (
            _clamp(float(v_mps), self.limits.max_speed_mps),
            _clamp(float(omega_radps), self.limits.max_angular_speed_radps),
        )
        self._command_time_s = now_s
        return self.target

    def stale(self, now_s: float) -> bool:
        """Whether the last command has timed out at ``now_s``."""
        return now_s - self._command_time_s >= self.limits.timeout_s - _TIME_EPS_S

    def update(self, now_s: float, dt_s: float) -> tuple[float, float]:
        """Advance by ``dt_s`` ending at ``now_s``; returns the twist ``(v_mps, omega_radps)`` to execute."""
        v, omega = self.current
        if self.halting:
            self.current = (
                _toward(v, 0.0, self.limits.halt_decel_mps2 * dt_s),
                _toward(omega, 0.0, self.limits.halt_angular_decel_radps2 * dt_s),
            )
            self.halting = self.current != (0.0, 0.0)
            return self.current
        v_target, omega_target = (0.0, 0.0) if self.stale(now_s) else self.target
        self.current = (
            _toward(v, v_target, self.limits.max_accel_mps2 * dt_s),
            _toward(omega, omega_target, self.limits.max_angular_accel_radps2 * dt_s),
        )
        return self.current

    def halt(self) -> None:
        """Emergency stop (the bump reflex): drop the command and stop at the halt deceleration."""
        self.target = (0.0, 0.0)
        self.halting = self.current != (0.0, 0.0)
