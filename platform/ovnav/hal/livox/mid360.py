"""The Livox MID-360 as a ``LidarSource``: discovery, configuration and 100 ms point frames over UDP.

``connect()`` binds the host ports, discovers the lidar (a broadcast on port 56000; the lidar
answers with its serial, address and command port), then sets the point data type, the host
address for points and IMU, the IMU switch and the sampling work mode. A receiver thread decodes
every datagram (numpy, one call per packet) and cuts the point stream into ``frame_period_s``
frames by the points' own timestamps. Bad datagrams are counted in ``stats`` and dropped.
"""

import collections
import select
import socket
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from ovnav.errors import UserError
from ovnav.hal.config import Mid360Config
from ovnav.hal.contract import LidarFrame, LidarSource, check_fresh
from ovnav.hal.livox import protocol as lp


@dataclass
class Mid360Stats:
    packets: int = 0
    points: int = 0
    imu_packets: int = 0
    frames: int = 0
    bad_packets: int = 0
    crc_mismatches: int = 0
    """Packets whose crc32 did not match (kept: whether the device fills it is unverified)."""
    lost_packets: int = 0
    """Gaps in ``udp_cnt``."""
    bad_reasons: dict[str, int] = field(default_factory=dict)
    decode_s: float = 0.0
    """Total time spent decoding datagrams."""


@dataclass(frozen=True)
class ImuSample:
    gyro_radps: np.ndarray
    accel_g: np.ndarray
    timestamp_ns: int


class FrameAssembler:
    """Cuts timestamped points into consecutive ``period_ns`` windows, aligned to the first point."""

    def __init__(self, period_ns: int):
        self.period_ns = period_ns
        self._start_ns: int | None = None
        self._parts: list[np.ndarray] = []

    def add(self, points: np.ndarray, times_ns: np.ndarray) -> list[tuple[int, np.ndarray]]:
        """Add (N, 4) points; returns the frames ``(start_ns, points)`` that this packet completed."""
        done = []
        if self._start_ns is None:
            self._start_ns = int(times_ns[0])
        while len(points):
            end_ns = self._start_ns + self.period_ns
            cut = int(np.searchsorted(times_ns, end_ns, side="left"))
            if cut:
                self._parts.append(points[:cut])
            if cut == len(points):
                break
            done.append(self._finish())
            points, times_ns = points[cut:], times_ns[cut:]
            skipped = max(0, (int(times_ns[0]) - end_ns) // self.period_ns)
            self._start_ns = end_ns + skipped * self.period_ns
        return done

    def _finish(self) -> tuple[int, np.ndarray]:
        frame = np.concatenate(self._parts) if self._parts else np.zeros((0, 4), np.float32)
        self._parts = []
        return self._start_ns, frame


class Mid360Lidar(LidarSource):
    def __init__(self, config: Mid360Config, connect_timeout_s: float = 3.0, queue_frames: int = 4):
        self.config = config
        self.connect_timeout_s = connect_timeout_s
        self.stats = Mid360Stats()
        self.device: dict | None = None
        self.latest_imu: ImuSample | None = None
        self._frames: collections.deque[LidarFrame] = collections.deque(maxlen=queue_frames)
        self._new_frame = threading.Condition()
        self._latest: LidarFrame | None = None
        self._assembler = FrameAssembler(int(config.frame_period_s * 1e9))
        self._last_udp_cnt: int | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._seq = 0

    # --- connection and commands ---------------------------------------------------------

    def connect(self) -> None:
        cfg = self.config
        self._data_socks: list[socket.socket] = []
        self._cmd_sock = self._bind(cfg.host_command_port)
        try:
            self._cmd_sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
            for port in (cfg.host_point_port, cfg.host_imu_port):
                self._data_socks.append(self._bind(port))
            self.device = self._discover()
            if cfg.configure:
                self._configure()
        except BaseException:
            self._close_sockets()
            raise
        self._stop.clear()
        self._thread = threading.Thread(target=self._receive, name="mid360-rx", daemon=True)
        self._thread.start()

    def _bind(self, port: int) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        try:
            sock.bind((self.config.host_ip, port))
        except OSError as err:
            sock.close()
            raise UserError(f"cannot bind {self.config.host_ip}:{port} for the MID-360 ({err}); check "
                            "[mid360].host_ip in the robot config is this computer's address") from None
        return sock

    def _request(self, cmd_id: int, data: bytes, address: tuple[str, int]) -> lp.Command:
        self._seq += 1
        self._cmd_sock.sendto(lp.encode_command(cmd_id, data, seq=self._seq), address)
        deadline = time.monotonic() + self.connect_timeout_s
        while (left := deadline - time.monotonic()) > 0:
            if not select.select([self._cmd_sock], [], [], left)[0]:
                break
            buf, _ = self._cmd_sock.recvfrom(2048)
            try:
                reply = lp.decode_command(buf)
            except lp.PacketError:
                self._count_bad("bad command frame")
                continue
            if reply.cmd_type == lp.CMD_ACK and reply.cmd_id == cmd_id and reply.seq == self._seq:
                return reply
        raise UserError(f"MID-360 did not answer command 0x{cmd_id:04x} at {address[0]}:{address[1]} within "
                        f"{self.connect_timeout_s} s; check power, cabling and [mid360] addresses in the robot config")

    def _discover(self) -> dict:
        reply = self._request(lp.CMD_DISCOVERY, b"", (self.config.broadcast_ip, self.config.discovery_port))
        device = lp.decode_discovery_ack(reply.data)
        if device["ip"] != self.config.lidar_ip:
            raise UserError(f"found a lidar at {device['ip']} (serial {device['serial']}) but the robot config says "
                            f"[mid360].lidar_ip = {self.config.lidar_ip!r}; set it to {device['ip']!r}")
        return device

    def _configure(self) -> None:
        cfg = self.config
        items = [(lp.KEY_POINT_DATA_TYPE, bytes([cfg.point_data_type])),
                 (lp.KEY_POINT_HOST_IP, lp.host_ip_value(cfg.host_ip, cfg.host_point_port, 56300)),
                 (lp.KEY_IMU_HOST_IP, lp.host_ip_value(cfg.host_ip, cfg.host_imu_port, 56400)),
                 (lp.KEY_IMU_ENABLE, bytes([int(cfg.imu_enabled)])),
                 (lp.KEY_WORK_MODE, bytes([lp.WORK_MODE_SAMPLING]))]
        reply = self._request(lp.CMD_SET_PARAMS, lp.encode_key_values(items), (cfg.lidar_ip, cfg.lidar_command_port))
        if not reply.data or reply.data[0] != 0:
            raise UserError(f"MID-360 rejected the configuration (ack {reply.data.hex()}); check the point data type")

    def disconnect(self) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None
            self._close_sockets()

    def _close_sockets(self) -> None:
        for sock in [self._cmd_sock, *self._data_socks]:
            sock.close()

    # --- receiving -----------------------------------------------------------------------

    def _count_bad(self, reason: str) -> None:
        self.stats.bad_packets += 1
        self.stats.bad_reasons[reason] = self.stats.bad_reasons.get(reason, 0) + 1

    def _receive(self) -> None:
        buf = bytearray(65536)
        while not self._stop.is_set():
            ready = select.select(self._data_socks, [], [], 0.05)[0]
            for sock in ready:
                n = sock.recv_into(buf)
                self.handle_datagram(bytes(buf[:n]))

    def handle_datagram(self, datagram: bytes) -> None:
        """Decode one datagram and feed the frame assembler; malformed input is counted, never raised."""
        t0 = time.perf_counter()
        try:
            packet = lp.decode_packet(datagram)
        except lp.PacketError as err:
            self._count_bad(str(err).split(" (")[0])
            return
        finally:
            self.stats.decode_s += time.perf_counter() - t0
        self.stats.crc_mismatches += not packet.crc_ok
        if isinstance(packet, lp.ImuPacket):
            self.stats.imu_packets += 1
            self.latest_imu = ImuSample(packet.gyro_radps, packet.accel_g, packet.header.timestamp_ns)
            return
        self.stats.packets += 1
        self.stats.points += len(packet.points)
        cnt = packet.header.udp_cnt
        if self._last_udp_cnt is not None:
            self.stats.lost_packets += (cnt - self._last_udp_cnt - 1) & 0xFFFF
        self._last_udp_cnt = cnt
        for start_ns, points in self._assembler.add(packet.points, packet.times_ns):
            frame = LidarFrame(points, start_ns, time.monotonic())
            with self._new_frame:
                self.stats.frames += 1
                self._latest = frame
                self._frames.append(frame)
                self._new_frame.notify_all()

    def read(self, timeout_s: float = 1.0, newest: bool = False) -> LidarFrame:
        """The next complete frame in order; with ``newest`` drop queued ones and wait for a fresh frame."""
        with self._new_frame:
            if newest:
                self._frames.clear()
            if not self._frames and not self._new_frame.wait_for(lambda: bool(self._frames), timeout_s):
                raise TimeoutError(f"no MID-360 frame within {timeout_s} s ({self.stats.packets} packets so far)")
            return self._frames.popleft()

    @property
    def last_received_s(self) -> float | None:
        latest = self._latest
        return None if latest is None else latest.received_s

    def read_latest(self, max_age_s: float) -> LidarFrame:
        with self._new_frame:
            return check_fresh(self._latest, max_age_s, "MID-360")
