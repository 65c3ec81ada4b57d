"""The Create 3 over ROS 2 DDS without ROS: Cyclone DDS participants, topics ``rt/<ns>/<name>``.

``Create3Link`` publishes ``geometry_msgs/Twist`` on ``cmd_vel`` (reliable writer, re-sent at
``cmd_rate_hz`` by a thread because the robot stops when commands go stale) and keeps the latest
``odom``, ``hazard_detection``, ``ir_intensity``, ``battery_state`` and ``dock_status`` from
best-effort readers served by one thread (``ReaderThread``) (sensor topics are best effort on the robot). Everything is plain CDR
(XCDR1) like ROS 2 over Cyclone.
"""

import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ovnav.hal.config import Create3Config
from ovnav.hal.create3 import messages as m


def cyclone_config_xml(network_interface: str = "auto", peers: tuple[str, ...] = ()) -> str:
    """A Cyclone DDS configuration binding one interface (``lo`` keeps tests on loopback).

    With ``peers`` discovery goes unicast to those addresses and multicast is off.
    """
    interface = "" if network_interface == "auto" else (
        f"<Interfaces><NetworkInterface name='{network_interface}'/></Interfaces>"
    )
    multicast = "<AllowMulticast>false</AllowMulticast>" if peers or network_interface == "lo" else ""
    peer_list = list(peers) or (["127.0.0.1"] if network_interface == "lo" else [])
    peer_xml = "".join(f"<Peer address='{p}'/>" for p in peer_list)
    discovery = f"<Discovery><Peers>{peer_xml}</Peers><ParticipantIndex>auto</ParticipantIndex>" \
        "<MaxAutoParticipantIndex>60</MaxAutoParticipantIndex></Discovery>" if peer_xml else ""
    return f"<CycloneDDS><Domain><General>{interface}{multicast}</General>{discovery}</Domain></CycloneDDS>"


_DOMAINS: dict[int, object] = {}
"""Cyclone allows one ``Domain`` object per id and process; participants of one process share it."""


def open_participant(domain_id: int, config_xml: str):
    """A ``DomainParticipant`` on ``domain_id`` configured by ``config_xml`` (no global env needed).

    The first participant of a domain in this process fixes its config. Returns ``(domain, participant)``.
    """
    from cyclonedds.domain import Domain, DomainParticipant

    if domain_id not in _DOMAINS:
        _DOMAINS[domain_id] = Domain(domain_id, config_xml)
    return _DOMAINS[domain_id], DomainParticipant(domain_id)


def sensor_qos():
    from cyclonedds.qos import Policy, Qos

    return Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(4),
               Policy.DataRepresentation(use_cdrv0_representation=True))


def command_qos():
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.util import duration

    return Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=10)), Policy.History.KeepLast(1),
               Policy.DataRepresentation(use_cdrv0_representation=True))


class ReaderThread:
    """Takes samples from DDS readers in one Python thread woken by a WaitSet.

    Listeners would run Python inside Cyclone's delivery path; in one process (fake robot and
    client, tests, the bench) that can deadlock on the GIL, so every reader is served from here.
    ``handler(name, sample)`` gets each valid sample (``InvalidSample``s of vanished writers are skipped).
    """

    def __init__(self, participant, readers: dict[str, object], types: dict[str, type], handler,
                 name: str = "dds-readers"):
        from cyclonedds.core import ReadCondition, SampleState, ViewState, InstanceState, WaitSet

        self._readers, self._types, self._handler = readers, types, handler
        self._waitset = WaitSet(participant)
        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        self._conditions = [ReadCondition(reader, mask) for reader in readers.values()]
        for condition in self._conditions:
            self._waitset.attach(condition)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        from cyclonedds.util import duration

        while not self._stop.is_set():
            self._waitset.wait(duration(milliseconds=50))
            for name, reader in self._readers.items():
                for sample in reader.take(16):
                    if isinstance(sample, self._types[name]):
                        self._handler(name, sample)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()
        for condition in self._conditions:
            self._waitset.detach(condition)


@dataclass
class Create3State:
    """The latest of each sensor topic; ``received_s`` holds ``time.monotonic()`` of arrival per topic."""

    pose_xy_yaw: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """Odometry pose (x m, y m, yaw rad) in the odom frame."""
    velocity_mps_radps: np.ndarray = field(default_factory=lambda: np.zeros(2))
    odom_stamp_ns: int = 0
    hazards: tuple[tuple[int, str], ...] = ()
    """(type, sensor frame id) of the current hazards."""
    ir_intensity: np.ndarray = field(default_factory=lambda: np.zeros(7, np.int16))
    battery_fraction: float = float("nan")
    is_docked: bool = False
    dock_visible: bool = False
    received_s: dict[str, float] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)

    def update(self, name: str, msg, now_s: float) -> None:
        """Fold in one message of topic ``name`` (the DDS mirror types and rclpy's share the fields)."""
        if name == "odom":
            p = msg.pose.pose
            self.pose_xy_yaw = np.array([p.position.x, p.position.y, m.quaternion_to_yaw(p.orientation)])
            self.velocity_mps_radps = np.array([msg.twist.twist.linear.x, msg.twist.twist.angular.z])
            self.odom_stamp_ns = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        elif name == "hazard_detection":
            self.hazards = tuple((int(d.type), d.header.frame_id) for d in msg.detections)
        elif name == "ir_intensity":
            self.ir_intensity = np.array([r.value for r in msg.readings], np.int16)
        elif name == "battery_state":
            self.battery_fraction = float(msg.percentage)
        elif name == "dock_status":
            self.is_docked, self.dock_visible = bool(msg.is_docked), bool(msg.dock_visible)
        self.received_s[name] = now_s
        self.counts[name] = self.counts.get(name, 0) + 1

    def copy(self) -> "Create3State":
        return Create3State(self.pose_xy_yaw.copy(), self.velocity_mps_radps.copy(), self.odom_stamp_ns, self.hazards,
                            self.ir_intensity.copy(), self.battery_fraction, self.is_docked, self.dock_visible,
                            dict(self.received_s), dict(self.counts))


class Create3Link:
    """A Cyclone DDS connection to a Create 3 (or the fake one in ``ovnav.hal.fakes.create3_dds``)."""

    def __init__(self, config: Create3Config, on_message: Callable[[str, object], None] | None = None):
        self.config = config
        self._on_message = on_message
        self._lock = threading.Lock()
        self._state = Create3State()
        self._twist = (0.0, 0.0)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._entities: list = []
        self.sent_count = 0

    def connect(self) -> None:
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        cfg = self.config
        domain, participant = open_participant(cfg.domain_id, cyclone_config_xml(cfg.network_interface, cfg.peers))
        cmd_topic = Topic(participant, m.dds_topic(cfg.namespace, "cmd_vel"), m.Twist)
        self._writer = DataWriter(participant, cmd_topic, qos=command_qos())
        readers = {}
        for name in m.SENSOR_TOPICS:
            topic = Topic(participant, m.dds_topic(cfg.namespace, name), m.TOPIC_TYPES[name])
            readers[name] = DataReader(participant, topic, qos=sensor_qos())
        self._entities = [domain, participant, cmd_topic, self._writer, readers]
        self._readers = ReaderThread(participant, readers, m.TOPIC_TYPES, self._store, "create3-readers")
        self._stop.clear()
        self._thread = threading.Thread(target=self._republish, name="create3-cmd_vel", daemon=True)
        self._thread.start()

    def _store(self, name: str, msg) -> None:
        now = time.monotonic()
        with self._lock:
            self._state.update(name, msg, now)
        if self._on_message is not None:
            self._on_message(name, msg)

    def state(self) -> Create3State:
        """A copy of the latest sensor state."""
        with self._lock:
            return self._state.copy()

    def wait_for(self, topic: str, timeout_s: float) -> bool:
        """Block until ``topic`` has delivered a message (discovery takes a fraction of a second)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self._lock:
                if topic in self._state.received_s:
                    return True
            time.sleep(0.01)
        return False

    def publish_twist(self, linear_mps: float, angular_radps: float) -> None:
        """Send a Twist now and keep re-sending it at ``cmd_rate_hz`` until replaced."""
        with self._lock:
            self._twist = (float(linear_mps), float(angular_radps))
        self._write(*self._twist)

    def _write(self, linear_mps: float, angular_radps: float) -> None:
        self._writer.write(m.Twist(m.Vector3(linear_mps, 0.0, 0.0), m.Vector3(0.0, 0.0, angular_radps)))
        self.sent_count += 1

    def _republish(self) -> None:
        period_s = 1.0 / self.config.cmd_rate_hz
        while not self._stop.wait(period_s):
            with self._lock:
                twist = self._twist
            self._write(*twist)

    def disconnect(self) -> None:
        """Send zero velocity (a few times: the writer is reliable but the link may be lossy), then close."""
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join()
        self._thread = None
        with self._lock:
            self._twist = (0.0, 0.0)
        for _ in range(3):
            self._write(0.0, 0.0)
        time.sleep(0.05)
        self._readers.stop()
        self._entities.clear()
