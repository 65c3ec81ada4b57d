"""A fake Livox MID-360 on UDP, written from the SDK2 protocol: it answers discovery and set-parameter
commands and streams point and IMU packets of a synthetic box room to the configured host ports.

Points follow a rosette-like non-repeating pattern over 360 deg x -7..52 deg at 200 k points/s
(96 points per packet, 480 us apart), ranges from a ``room_half_m`` square room with floor and
ceiling. ``send_packets(n)`` streams as fast as possible (tests); ``start_streaming()`` paces them in
real time (the benchmark). ``send_raw`` injects arbitrary datagrams.
"""

import math
import select
import socket
import struct
import threading
import time

import numpy as np

from ovnav.hal.livox import protocol as lp

POINT_RATE_HZ = 200_000
PACKET_SPAN_NS = lp.POINTS_PER_PACKET * 1_000_000_000 // POINT_RATE_HZ  # 480 us
GOLDEN = (math.sqrt(5) - 1) / 2


class Mid360Sender:
    def __init__(self, lidar_ip: str = "127.0.0.1", discovery_port: int = 56000, command_port: int = 56100,
                 serial: str = "47MDL9N0012", room_half_m: float = 3.0, lidar_height_m: float = 0.35,
                 ceiling_m: float = 2.5, seed: int = 0):
        self.lidar_ip, self.serial = lidar_ip, serial
        self.room_half_m, self.lidar_height_m, self.ceiling_m = room_half_m, lidar_height_m, ceiling_m
        self.point_data_type = lp.DATA_CARTESIAN_32
        self.host: tuple[str, int] | None = None
        self.imu_host: tuple[str, int] | None = None
        self.imu_enabled = False
        self.work_mode = lp.WORK_MODE_IDLE
        self.commands: list[lp.Command] = []
        self._rng = np.random.default_rng(seed)
        self._point_index = 0
        self._udp_cnt = 0
        self._t0_ns = 1_000_000_000
        self._sent_ns = 0
        self._disc = self._bind(discovery_port)
        self._cmd = self._bind(command_port)
        self._data = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._lock = threading.Lock()

    def _bind(self, port: int) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(("" if port else self.lidar_ip, port))
        return sock

    def __enter__(self) -> "Mid360Sender":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        """Answer commands in a thread."""
        thread = threading.Thread(target=self._serve, name="fake-mid360-cmd", daemon=True)
        thread.start()
        self._threads.append(thread)

    def stop(self) -> None:
        self._stop.set()
        for thread in self._threads:
            thread.join()
        for sock in (self._disc, self._cmd, self._data):
            sock.close()

    @property
    def streaming(self) -> bool:
        return self.work_mode == lp.WORK_MODE_SAMPLING and self.host is not None

    def _serve(self) -> None:
        while not self._stop.is_set():
            for sock in select.select([self._disc, self._cmd], [], [], 0.05)[0]:
                buf, sender = sock.recvfrom(2048)
                try:
                    request = lp.decode_command(buf)
                except lp.PacketError:
                    continue
                self.commands.append(request)
                reply = self._answer(request)
                if reply is not None:
                    sock.sendto(lp.encode_command(request.cmd_id, reply, request.seq, lp.CMD_ACK, lp.SENDER_LIDAR),
                                sender)

    def _answer(self, request: lp.Command) -> bytes | None:
        if request.cmd_id == lp.CMD_DISCOVERY:
            return lp.encode_discovery_ack(self.serial, self.lidar_ip, self._cmd.getsockname()[1])
        if request.cmd_id != lp.CMD_SET_PARAMS:
            return struct.pack("<B", 1)
        try:
            items = lp.decode_key_values(request.data)
        except lp.PacketError:
            return struct.pack("<BH", 1, 0xFFFF)
        with self._lock:
            for key, value in items:
                if key == lp.KEY_POINT_DATA_TYPE:
                    if value[0] not in (1, 2, 3):
                        return struct.pack("<BH", 1, key)
                    self.point_data_type = value[0]
                elif key in (lp.KEY_POINT_HOST_IP, lp.KEY_IMU_HOST_IP):
                    address = (".".join(str(b) for b in value[:4]), struct.unpack_from("<H", value, 4)[0])
                    if key == lp.KEY_POINT_HOST_IP:
                        self.host = address
                    else:
                        self.imu_host = address
                elif key == lp.KEY_IMU_ENABLE:
                    self.imu_enabled = bool(value[0])
                elif key == lp.KEY_WORK_MODE:
                    self.work_mode = value[0]
        return struct.pack("<BH", 0, 0)

    # --- point generation -------------------------------------------------------------------

    def scan_points(self, n: int) -> np.ndarray:
        """(n, 3) points (m, lidar frame) of the next n beams of the scan pattern."""
        k = self._point_index + np.arange(n)
        self._point_index += n
        azimuth = 2 * np.pi * ((k * GOLDEN) % 1.0)
        elevation = np.radians(-7 + 59 * (0.5 + 0.5 * np.sin(k * 0.0137)))
        d = np.stack([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)], 1)
        with np.errstate(divide="ignore"):
            t_wall_x = self.room_half_m / np.abs(d[:, 0])
            t_wall_y = self.room_half_m / np.abs(d[:, 1])
            up_m, down_m = self.ceiling_m - self.lidar_height_m, self.lidar_height_m
            t_z = np.where(d[:, 2] > 0, up_m / d[:, 2], down_m / -d[:, 2])
        t = np.minimum(np.minimum(t_wall_x, t_wall_y), t_z)
        return d * (t[:, None] + self._rng.normal(0, 0.01, n)[:, None])

    def next_packet(self) -> bytes:
        """The next point datagram in the current data type."""
        xyz = self.scan_points(lp.POINTS_PER_PACKET)
        reflectivity = np.clip(self._rng.normal(60, 20, len(xyz)), 0, 255)
        records = lp.points_to_records(xyz, reflectivity, self.point_data_type)
        timestamp_ns = self._t0_ns + self._sent_ns
        span_0p1us = (PACKET_SPAN_NS * (lp.POINTS_PER_PACKET - 1) // lp.POINTS_PER_PACKET) // 100
        packet = lp.encode_packet(self.point_data_type, records, timestamp_ns, span_0p1us, self._udp_cnt,
                                  (self._sent_ns // 100_000_000) & 0xFF)
        self._udp_cnt += 1
        self._sent_ns += PACKET_SPAN_NS
        return packet

    def imu_packet(self) -> bytes:
        rec = np.zeros(1, lp.POINT_DTYPES[lp.DATA_IMU])
        rec["gyro"] = self._rng.normal(0, 0.002, 3)
        rec["accel"] = (0.0, 0.0, 1.0)
        return lp.encode_packet(lp.DATA_IMU, rec, self._t0_ns + self._sent_ns, 0)

    def send_packets(self, n: int, imu_every: int = 10) -> None:
        """Send n point packets (and an IMU packet every ``imu_every``) as fast as the socket takes them."""
        if not self.streaming:
            raise RuntimeError("the lidar has not been configured to sample (work mode / host address)")
        for i in range(n):
            self._data.sendto(self.next_packet(), self.host)
            if self.imu_enabled and self.imu_host and i % imu_every == 0:
                self._data.sendto(self.imu_packet(), self.imu_host)
            if i % 64 == 63:
                time.sleep(0.001)

    def send_raw(self, datagram: bytes, imu: bool = False) -> None:
        self._data.sendto(datagram, self.imu_host if imu else self.host)

    def start_streaming(self, burst_s: float = 0.005) -> None:
        """Stream in real time from a thread (packets in bursts every ``burst_s``) until ``stop()``."""
        def stream() -> None:
            start = time.monotonic()
            while not self._stop.is_set():
                if not self.streaming:
                    time.sleep(0.01)
                    start = time.monotonic() - self._sent_ns / 1e9
                    continue
                due = int((time.monotonic() - start) * 1e9 // PACKET_SPAN_NS) - self._sent_ns // PACKET_SPAN_NS
                for _ in range(max(0, due)):
                    self._data.sendto(self.next_packet(), self.host)
                    if self.imu_enabled and self.imu_host and self._udp_cnt % 20 == 0:
                        self._data.sendto(self.imu_packet(), self.imu_host)
                time.sleep(burst_s)

        thread = threading.Thread(target=stream, name="fake-mid360-stream", daemon=True)
        thread.start()
        self._threads.append(thread)
