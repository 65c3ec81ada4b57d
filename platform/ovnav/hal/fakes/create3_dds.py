"""A fake iRobot Create 3 on ROS 2 DDS: a real Cyclone participant that drives like the robot.

It subscribes ``rt/<ns>/cmd_vel``, applies the robot's speed and acceleration limits and its command
timeout (zero after 0.5 s without a Twist), integrates a unicycle in a square walled arena and
publishes ``odom`` (20 Hz), ``hazard_detection`` (bump at a wall, cliff in a configured disc),
``ir_intensity`` (7 sensors, brighter near walls), ``battery_state`` and ``dock_status``.
Every received Twist is kept in ``received`` as ``(monotonic_s, linear_mps, angular_radps)``.
"""

import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from ovnav.hal.create3 import messages as m
from ovnav.hal.create3.dds import ReaderThread, command_qos, cyclone_config_xml, open_participant, sensor_qos

IR_SENSOR_ANGLES_RAD = np.radians([65.3, 38.0, 20.0, 3.0, -14.25, -34.0, -65.3])
"""Approximate bearing of the 7 front IR sensors (left to right, as on the robot)."""


@dataclass(frozen=True)
class FakeCreate3Params:
    max_linear_mps: float = 0.306
    max_angular_radps: float = 1.9
    linear_accel_mps2: float = 0.9
    angular_accel_radps2: float = 7.725
    cmd_timeout_s: float = 0.5
    arena_half_m: float = 2.0
    """Walls at x, y = +-arena_half_m."""
    body_radius_m: float = 0.17
    cliff_xy_r_m: tuple[float, float, float] | None = None
    """A disc (x, y, radius) whose rim reads as a cliff."""
    physics_hz: float = 100.0
    odom_hz: float = 20.0


class FakeCreate3:
    """Run with ``start()``/``stop()`` or as a context manager."""

    def __init__(self, domain_id: int, namespace: str = "", params: FakeCreate3Params = FakeCreate3Params(),
                 network_interface: str = "lo"):
        self.domain_id, self.namespace, self.params = domain_id, namespace, params
        self.network_interface = network_interface
        self.pose = np.zeros(3)
        self.velocity = np.zeros(2)
        self.received: list[tuple[float, float, float]] = []
        self._command = (0.0, 0.0)
        self._command_time_s = -math.inf
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> "FakeCreate3":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        domain, participant = open_participant(self.domain_id, cyclone_config_xml(self.network_interface))
        topics = {name: Topic(participant, m.dds_topic(self.namespace, name), cls)
                  for name, cls in m.TOPIC_TYPES.items()}
        self._writers = {name: DataWriter(participant, topics[name], qos=sensor_qos()) for name in m.SENSOR_TOPICS}
        reader = DataReader(participant, topics["cmd_vel"], qos=command_qos())
        self._reader_thread = ReaderThread(participant, {"cmd_vel": reader}, {"cmd_vel": m.Twist},
                                           self._on_cmd_vel, "fake-create3-cmd_vel")
        self._entities = [domain, participant, topics, reader]
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="fake-create3", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None
            self._reader_thread.stop()
            self._writers.clear()
            self._entities.clear()

    def _on_cmd_vel(self, name: str, msg: m.Twist) -> None:
        now = time.monotonic()
        with self._lock:
            self._command = (msg.linear.x, msg.angular.z)
            self._command_time_s = now
            self.received.append((now, msg.linear.x, msg.angular.z))

    def last_command(self) -> tuple[float, float, float] | None:
        with self._lock:
            return self.received[-1] if self.received else None

    def hazards(self) -> list[tuple[int, str]]:
        """(type, frame_id) of the current hazards: bump zone facing a wall, or cliff sensors over the rim."""
        p = self.params
        x, y, yaw = self.pose
        out = []
        for wall_angle, gap in ((0.0, p.arena_half_m - x), (math.pi, p.arena_half_m + x),
                                (math.pi / 2, p.arena_half_m - y), (-math.pi / 2, p.arena_half_m + y)):
            if gap <= p.body_radius_m + 0.005:
                bearing = math.degrees(math.atan2(math.sin(wall_angle - yaw), math.cos(wall_angle - yaw)))
                if abs(bearing) <= 75:
                    zone = ("front_center" if abs(bearing) < 15 else
                            ("front_left" if bearing > 0 else "front_right") if abs(bearing) < 45 else
                            ("left" if bearing > 0 else "right"))
                    out.append((m.HAZARD_BUMP, f"bump_{zone}"))
        if p.cliff_xy_r_m is not None:
            cx, cy, r = p.cliff_xy_r_m
            for name, (sx, sy) in {"cliff_front_left": (0.16, 0.045), "cliff_front_right": (0.16, -0.045)}.items():
                wx = x + sx * math.cos(yaw) - sy * math.sin(yaw)
                wy = y + sx * math.sin(yaw) + sy * math.cos(yaw)
                if math.hypot(wx - cx, wy - cy) >= r:
                    out.append((m.HAZARD_CLIFF, name))
        return out

    def _ir(self) -> list[int]:
        p = self.params
        x, y, yaw = self.pose
        values = []
        for angle in IR_SENSOR_ANGLES_RAD:
            heading = yaw + angle
            c, s = math.cos(heading), math.sin(heading)
            dists = [(p.arena_half_m - x) / c if c > 1e-6 else math.inf,
                     (-p.arena_half_m - x) / c if c < -1e-6 else math.inf,
                     (p.arena_half_m - y) / s if s > 1e-6 else math.inf,
                     (-p.arena_half_m - y) / s if s < -1e-6 else math.inf]
            range_m = min(dists) - p.body_radius_m
            values.append(int(np.clip(3500 * math.exp(-max(range_m, 0.0) / 0.05), 0, 4095)) if range_m < 0.2 else 0)
        return values

    def _step(self, dt_s: float, now_s: float) -> None:
        p = self.params
        with self._lock:
            fresh = now_s - self._command_time_s <= p.cmd_timeout_s
            v_cmd, w_cmd = self._command if fresh else (0.0, 0.0)
        target = np.array([np.clip(v_cmd, -p.max_linear_mps, p.max_linear_mps),
                           np.clip(w_cmd, -p.max_angular_radps, p.max_angular_radps)])
        max_dv = np.array([p.linear_accel_mps2, p.angular_accel_radps2]) * dt_s
        self.velocity = self.velocity + np.clip(target - self.velocity, -max_dv, max_dv)
        x, y, yaw = self.pose
        nx = x + self.velocity[0] * math.cos(yaw) * dt_s
        ny = y + self.velocity[0] * math.sin(yaw) * dt_s
        limit = p.arena_half_m - p.body_radius_m
        if abs(nx) > limit or abs(ny) > limit:
            nx, ny = float(np.clip(nx, -limit, limit)), float(np.clip(ny, -limit, limit))
            self.velocity[0] = 0.0
        yaw = math.atan2(math.sin(yaw + self.velocity[1] * dt_s), math.cos(yaw + self.velocity[1] * dt_s))
        self.pose = np.array([nx, ny, yaw])

    def _header(self, stamp_ns: int, frame_id: str) -> m.Header:
        return m.Header(m.Time.from_ns(stamp_ns), frame_id)

    def _publish(self, tick: int) -> None:
        stamp = time.time_ns()
        x, y, yaw = self.pose
        per_odom = max(1, round(self.params.physics_hz / self.params.odom_hz))
        if tick % per_odom == 0:
            odom = m.Odometry(self._header(stamp, "odom"), "base_link")
            odom.pose.pose = m.Pose(m.Point(x, y, 0.0), m.yaw_to_quaternion(yaw))
            odom.twist.twist = m.Twist(m.Vector3(self.velocity[0], 0, 0), m.Vector3(0, 0, self.velocity[1]))
            self._writers["odom"].write(odom)
            detections = [m.HazardDetection(self._header(stamp, frame), kind) for kind, frame in self.hazards()]
            self._writers["hazard_detection"].write(m.HazardDetectionVector(self._header(stamp, "base_link"),
                                                                            detections))
            readings = [m.IrIntensity(self._header(stamp, f"ir_intensity_{i}"), v) for i, v in enumerate(self._ir())]
            self._writers["ir_intensity"].write(m.IrIntensityVector(self._header(stamp, "base_link"), readings))
        if tick % int(self.params.physics_hz) == 0:
            self._writers["battery_state"].write(m.BatteryState(self._header(stamp, ""), voltage=14.4,
                                                                percentage=0.87, present=True))
            self._writers["dock_status"].write(m.DockStatus(self._header(stamp, "base_link"), False, False))

    def _run(self) -> None:
        period_s = 1.0 / self.params.physics_hz
        tick, next_s = 0, time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            self._step(period_s, now)
            self._publish(tick)
            tick += 1
            next_s += period_s
            self._stop.wait(max(0.0, next_s - time.monotonic()))
