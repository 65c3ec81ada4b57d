"""The real robot: Create 3 base (ROS 2 DDS), ZED X camera and MID-360 lidar behind one ``Robot``.

Every address, port and id comes from the robot config file (``ovnav.hal.config``). A safety thread
runs at 20 Hz next to the policy: it feeds hazards and sensor arrival times to the ``SafetyGuard``
and re-sends its decision, so a stalled policy or sensor, or a bump, changes the twist on the wire
even while the policy is busy.
"""

import importlib
import threading
import time
from typing import Any

import numpy as np

from ovnav.errors import UserError
from ovnav.hal.config import RobotConfig, load_config
from ovnav.hal.contract import (LIDAR_FEATURES, ODOMETRY_FEATURES, Feature, Robot, StaleSensor,
                                camera_features)
from ovnav.hal.safety import SafeCommand, SafetyGuard
from ovnav.sim.camera import PROFILES, profile

BASE_TRANSPORTS: dict[str, str] = {
    "cyclonedds": "ovnav.hal.create3.dds:Create3Link",
    "rclpy": "ovnav.hal.create3.ros2:Create3Ros2Link",
}
SAFETY_PERIOD_S = 0.05


def _load(path: str):
    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


class RealRobot(Robot):
    name = "create3"
    control_period_s = 0.05
    """Closed-loop motion runs at the odometry rate (20 Hz)."""

    def __init__(self, config: RobotConfig | None = None, max_speed_mps: float | None = None,
                 camera_wait_s: float = 1.0, startup_timeout_s: float = 5.0):
        self.config = config if config is not None else load_config()
        self.guard = SafetyGuard(self.config.safety, max_speed_mps)
        self.camera_wait_s = camera_wait_s
        self.startup_timeout_s = startup_timeout_s
        self.base = _load(BASE_TRANSPORTS[self.config.create3.transport])(self.config.create3)
        self.camera = None
        self.lidar = None
        if self.config.zedx.enabled:
            from ovnav.hal.zedx import ZedXCamera

            self.camera = ZedXCamera(self.config.zedx)
        if self.config.mid360.enabled:
            from ovnav.hal.livox.mid360 import Mid360Lidar

            self.lidar = Mid360Lidar(self.config.mid360)
        self.last_command = SafeCommand(0.0, 0.0, "ok")
        self._published = (0.0, 0.0)
        self._send_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def observation_features(self) -> dict[str, Feature]:
        from ovnav.hal.zedx import RESOLUTIONS_PX

        out = dict(ODOMETRY_FEATURES)
        cfg = self.config.zedx
        if cfg.enabled:
            delivered = getattr(self.camera, "intrinsics", None)
            if delivered is not None:
                width, height = delivered.width_px, delivered.height_px
            else:
                nominal = PROFILES["zedx"].with_resolution(*RESOLUTIONS_PX[cfg.resolution])
                if cfg.crop_to != "none":
                    nominal = nominal.cropped_to(profile(cfg.crop_to), "zedx")
                width, height = nominal.width_px, nominal.height_px
            out.update(camera_features(height, width, cfg.depth))
        if self.config.mid360.enabled:
            out.update(LIDAR_FEATURES)
        return out

    @property
    def is_connected(self) -> bool:
        return self._thread is not None

    def connect(self) -> None:
        started = []
        try:
            for device in (self.base, self.camera, self.lidar):
                if device is not None:
                    device.connect()
                    started.append(device)
            self._wait_for_sensors()
        except BaseException:
            for device in reversed(started):
                device.disconnect()
            raise
        now = time.monotonic()
        for sensor in ("odom",) + (("camera",) if self.camera else ()) + (("lidar",) if self.lidar else ()):
            self.guard.watch_sensor(sensor, now)
        self._stop.clear()
        self._thread = threading.Thread(target=self._safety_loop, name="safety", daemon=True)
        self._thread.start()

    def _wait_for_sensors(self) -> None:
        """Every enabled sensor delivers once before the robot may move (a UserError says which did not)."""
        timeout_s = self.startup_timeout_s
        cfg = self.config
        if not self.base.wait_for("odom", timeout_s):
            raise UserError(f"no odometry from the Create 3 within {timeout_s} s (DDS domain {cfg.create3.domain_id}, "
                            f"namespace {cfg.create3.namespace!r}, interface {cfg.create3.network_interface!r}); check "
                            f"[create3] in {cfg.source} and that the robot's RMW is Cyclone DDS")
        for name, device in (("ZED X", self.camera), ("MID-360", self.lidar)):
            if device is not None:
                try:
                    device.read(timeout_s=timeout_s)
                except TimeoutError as err:
                    raise UserError(f"{name}: {err}; check its section in {cfg.source}") from None

    def _sensor_times(self) -> tuple[tuple, dict[str, float]]:
        state = self.base.state()
        times = {}
        if "odom" in state.received_s:
            times["odom"] = state.received_s["odom"]
        for name, device in (("camera", self.camera), ("lidar", self.lidar)):
            if device is not None and device.last_received_s is not None:
                times[name] = device.last_received_s
        return state, times

    def _publish(self, cmd: SafeCommand) -> None:
        with self._send_lock:
            self.last_command = cmd
            self._published = (cmd.linear_mps, cmd.angular_radps)
            self.base.publish_twist(cmd.linear_mps, cmd.angular_radps)

    def _safety_loop(self) -> None:
        while not self._stop.wait(SAFETY_PERIOD_S):
            state, times = self._sensor_times()
            now = time.monotonic()
            self.guard.observe(now, state.hazards, times)
            cmd = self.guard.decide(now)
            if (cmd.linear_mps, cmd.angular_radps) != self._published:
                self._publish(cmd)

    def send_action(self, action: dict[str, float]) -> dict[str, float]:
        state, times = self._sensor_times()
        now = time.monotonic()
        self.guard.observe(now, state.hazards, times)
        cmd = self.guard.request(action["linear_mps"], action["angular_radps"], now)
        self._publish(cmd)
        return cmd.as_action()

    def get_odometry(self) -> dict[str, Any]:
        state = self.base.state()
        x, y, yaw = state.pose_xy_yaw
        kinds = {kind for kind, _ in state.hazards}
        return {
            "odom.x_m": float(x), "odom.y_m": float(y), "odom.yaw_rad": float(yaw),
            "odom.linear_mps": float(state.velocity_mps_radps[0]),
            "odom.angular_radps": float(state.velocity_mps_radps[1]),
            "hazard.bump": 1 in kinds, "hazard.cliff": 2 in kinds, "hazards": state.hazards,
            "ir_intensity": state.ir_intensity, "battery_fraction": state.battery_fraction,
            "timestamp_s": time.monotonic(),
        }

    def get_observation(self) -> dict[str, Any]:
        obs = self.get_odometry()
        if self.camera is not None:
            try:
                frame = self.camera.read_latest(max_age_s=0.2)
            except StaleSensor:
                frame = self.camera.read(timeout_s=self.camera_wait_s)
            obs["rgb"] = frame.rgb
            if frame.depth_m is not None:
                obs["depth_m"] = frame.depth_m
        if self.lidar is not None:
            try:
                points = self.lidar.read_latest(max_age_s=self.config.safety.watchdog_s).points.copy()
                points[:, :3] += np.asarray(self.config.mid360.mount_xyz_m, np.float32)
            except StaleSensor:
                points = np.zeros((0, 4), np.float32)
            obs["lidar_points"] = points
        return obs

    def disconnect(self) -> None:
        """Stop the safety thread, send zero velocity, close every device (idempotent)."""
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join()
        self._thread = None
        try:
            self._publish(SafeCommand(0.0, 0.0, "shutdown"))
        finally:
            for device in (self.lidar, self.camera, self.base):
                if device is not None:
                    device.disconnect()
