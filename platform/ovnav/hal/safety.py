"""The safety layer every backend sends its twists through.

``SafetyGuard.decide`` turns the policy's latest request into the twist that may be sent, in this
order: a stalled sensor (older than ``watchdog_s``) -> zero; a new bump or cliff -> back off at
``backoff_mps`` for ``backoff_s``; a stalled policy (no request for ``watchdog_s``) -> zero; else the
request clipped to the speed limits, with forward motion refused while a bump or cliff persists.
``stop_on_signals`` turns SIGTERM into an exception so that ``with robot:`` always ends with the
zero twist its ``disconnect`` sends (Ctrl-C already raises ``KeyboardInterrupt``).
"""

import contextlib
import math
import signal
import threading
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from ovnav.errors import UserError
from ovnav.hal.config import SafetyConfig

STOPPING_HAZARDS = frozenset({1, 2})
"""Hazard types that stop the robot and back it off: BUMP 1, CLIFF 2 (irobot_create_msgs)."""


@dataclass(frozen=True)
class SpeedLimits:
    max_linear_mps: float
    max_angular_radps: float

    @classmethod
    def from_config(cls, config: SafetyConfig, max_speed_mps: float | None = None) -> "SpeedLimits":
        """The robot's limits, lowered (never raised) by ``--max-speed``."""
        linear = config.max_linear_mps
        if max_speed_mps is not None:
            if not 0 < max_speed_mps:
                raise UserError(f"--max-speed {max_speed_mps}: must be a positive speed in m/s")
            linear = min(linear, max_speed_mps)
        return cls(linear, config.max_angular_radps)

    def clip(self, linear_mps: float, angular_radps: float) -> tuple[float, float]:
        return (float(np.clip(linear_mps, -self.max_linear_mps, self.max_linear_mps)),
                float(np.clip(angular_radps, -self.max_angular_radps, self.max_angular_radps)))


@dataclass(frozen=True)
class SafeCommand:
    linear_mps: float
    angular_radps: float
    reason: str
    """``ok``, ``clipped``, ``backoff``, ``hazard``, ``policy stalled``, ``<sensor> stalled``."""

    def as_action(self) -> dict[str, float]:
        return {"linear_mps": self.linear_mps, "angular_radps": self.angular_radps}


class SafetyGuard:
    """Thread-safe; ``now_s`` is whatever clock the backend runs on (monotonic, or sim time)."""

    def __init__(self, config: SafetyConfig, max_speed_mps: float | None = None):
        self.config = config
        self.limits = SpeedLimits.from_config(config, max_speed_mps)
        self._lock = threading.Lock()
        self._request = (0.0, 0.0)
        self._request_s = -math.inf
        self._backoff_until_s = -math.inf
        self._stopping: frozenset[str] = frozenset()
        self._sensor_s: dict[str, float] = {}
        self.events: list[tuple[float, str]] = []
        """(time, what) of every safety intervention that changed the reason."""
        self._last_reason = "ok"

    def request(self, linear_mps: float, angular_radps: float, now_s: float) -> SafeCommand:
        """Record the policy's twist (a heartbeat) and return what may be sent now."""
        with self._lock:
            self._request = (float(linear_mps), float(angular_radps))
            self._request_s = now_s
        return self.decide(now_s)

    def observe(self, now_s: float, hazards: tuple[tuple[int, str], ...] = (),
                sensor_times_s: dict[str, float] | None = None) -> None:
        """Feed the current hazards and each sensor's last arrival time; a new bump/cliff starts a back-off."""
        stopping = frozenset(name for kind, name in hazards if kind in STOPPING_HAZARDS)
        with self._lock:
            if stopping - self._stopping and now_s >= self._backoff_until_s:
                self._backoff_until_s = now_s + self.config.backoff_s
            self._stopping = stopping
            if sensor_times_s:
                self._sensor_s.update(sensor_times_s)

    def watch_sensor(self, name: str, now_s: float) -> None:
        """Start watching ``name`` from ``now_s`` (its first message must arrive within ``watchdog_s``)."""
        with self._lock:
            self._sensor_s.setdefault(name, now_s)

    def decide(self, now_s: float) -> SafeCommand:
        cfg = self.config
        with self._lock:
            stale = sorted(name for name, t in self._sensor_s.items() if now_s - t > cfg.watchdog_s)
            if stale:
                cmd = SafeCommand(0.0, 0.0, f"{','.join(stale)} stalled")
            elif now_s < self._backoff_until_s:
                cmd = SafeCommand(max(cfg.backoff_mps, -self.limits.max_linear_mps), 0.0, "backoff")
            elif now_s - self._request_s > cfg.watchdog_s:
                cmd = SafeCommand(0.0, 0.0, "policy stalled")
            else:
                linear, angular = self.limits.clip(*self._request)
                reason = "ok" if (linear, angular) == self._request else "clipped"
                if self._stopping and linear > 0:
                    linear, reason = 0.0, "hazard"
                cmd = SafeCommand(linear, angular, reason)
            if cmd.reason != self._last_reason:
                self._last_reason = cmd.reason
                if cmd.reason not in ("ok", "clipped"):
                    self.events.append((now_s, cmd.reason))
        return cmd


class Terminated(Exception):
    """The process received SIGTERM; raised in the main thread so cleanup runs."""


@contextlib.contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within the block SIGTERM raises ``Terminated`` (and SIGINT ``KeyboardInterrupt``) in the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_term(signum, frame):
        raise Terminated(f"signal {signum}")

    previous = {sig: signal.signal(sig, handler) for sig, handler in
                ((signal.SIGTERM, on_term), (signal.SIGINT, signal.default_int_handler))}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
