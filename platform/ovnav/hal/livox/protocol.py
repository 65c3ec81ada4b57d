"""Livox SDK2 wire formats (all little-endian): point/IMU packets and the 24-byte command frame.

Point and IMU packets: a 36-byte header ``<BHHHHBBB12sIQ`` (version, length, time_interval in
0.1 us, dot_num, udp_cnt, frame_cnt, data_type, time_type, reserved, crc32 of bytes[28:length],
timestamp ns of the first point) followed by ``dot_num`` records of the data type:
1 Cartesian 32-bit mm (14 B), 2 Cartesian 16-bit 10 mm (8 B), 3 spherical (10 B), 0 IMU (24 B).
Commands: ``<BBHIHBB6sHI`` (sof 0xAA, version, length, seq, cmd_id, cmd_type, sender, reserved,
crc16 CCITT-FALSE of bytes[0:18], crc32 of the data) then the data.
"""

import binascii
import struct
import zlib
from dataclasses import dataclass

import numpy as np

HEADER = struct.Struct("<BHHHHBBB12sIQ")
HEADER_SIZE = HEADER.size  # 36
CRC32_START = 28
"""The packet crc32 covers bytes[28:length] (the timestamp and the data)."""

DATA_IMU, DATA_CARTESIAN_32, DATA_CARTESIAN_16, DATA_SPHERICAL = 0, 1, 2, 3
POINT_DTYPES: dict[int, np.dtype] = {
    DATA_IMU: np.dtype([("gyro", "<f4", 3), ("accel", "<f4", 3)]),
    DATA_CARTESIAN_32: np.dtype([("x", "<i4"), ("y", "<i4"), ("z", "<i4"), ("reflectivity", "u1"), ("tag", "u1")]),
    DATA_CARTESIAN_16: np.dtype([("x", "<i2"), ("y", "<i2"), ("z", "<i2"), ("reflectivity", "u1"), ("tag", "u1")]),
    DATA_SPHERICAL: np.dtype([("depth", "<u4"), ("zenith", "<u2"), ("azimuth", "<u2"),
                              ("reflectivity", "u1"), ("tag", "u1")]),
}
POINTS_PER_PACKET = 96

COMMAND = struct.Struct("<BBHIHBB6sHI")
COMMAND_SIZE = COMMAND.size  # 24
SOF = 0xAA
CMD_DISCOVERY, CMD_SET_PARAMS, CMD_QUERY, CMD_REBOOT = 0x0000, 0x0100, 0x0101, 0x0200
CMD_REQUEST, CMD_ACK = 0, 1
SENDER_HOST, SENDER_LIDAR = 0, 1
KEY_POINT_DATA_TYPE = 0x0000
KEY_POINT_HOST_IP = 0x0006
KEY_IMU_HOST_IP = 0x0007
KEY_WORK_MODE = 0x001A
KEY_IMU_ENABLE = 0x001C
WORK_MODE_SAMPLING, WORK_MODE_IDLE = 1, 2
DEVICE_TYPE_MID360 = 9


class PacketError(ValueError):
    """A datagram that is not a valid Livox packet (the reason is the message)."""


@dataclass(frozen=True)
class PacketHeader:
    version: int
    length: int
    time_interval_0p1us: int
    dot_num: int
    udp_cnt: int
    frame_cnt: int
    data_type: int
    time_type: int
    crc32: int
    timestamp_ns: int


@dataclass(frozen=True)
class PointPacket:
    header: PacketHeader
    points: np.ndarray
    """(N, 4) float32: x, y, z in metres (lidar frame), reflectivity 0..255."""
    times_ns: np.ndarray
    """(N,) int64 timestamp of each point (evenly spread over time_interval)."""
    crc_ok: bool


@dataclass(frozen=True)
class ImuPacket:
    header: PacketHeader
    gyro_radps: np.ndarray
    """(3,) float32."""
    accel_g: np.ndarray
    """(3,) float32, in units of g."""
    crc_ok: bool


def parse_header(buf: bytes) -> PacketHeader:
    if len(buf) < HEADER_SIZE:
        raise PacketError(f"truncated header ({len(buf)} < {HEADER_SIZE} bytes)")
    v, length, interval, dots, udp_cnt, frame_cnt, dtype, ttype, _, crc, ts = HEADER.unpack_from(buf)
    return PacketHeader(v, length, interval, dots, udp_cnt, frame_cnt, dtype, ttype, crc, ts)


def decode_packet(buf: bytes) -> PointPacket | ImuPacket:
    """Decode one datagram; raises ``PacketError`` for anything malformed (never another exception)."""
    h = parse_header(buf)
    if h.version != 0:
        raise PacketError(f"unknown version {h.version}")
    if h.data_type not in POINT_DTYPES:
        raise PacketError(f"unknown data type {h.data_type}")
    dtype = POINT_DTYPES[h.data_type]
    expected = HEADER_SIZE + h.dot_num * dtype.itemsize
    if h.length != len(buf) or h.length != expected:
        raise PacketError(f"length mismatch (header {h.length}, datagram {len(buf)}, {h.dot_num} dots need {expected})")
    crc_ok = zlib.crc32(memoryview(buf)[CRC32_START:h.length]) == h.crc32
    records = np.frombuffer(buf, dtype, count=h.dot_num, offset=HEADER_SIZE)
    if h.data_type == DATA_IMU:
        if h.dot_num != 1:
            raise PacketError(f"IMU packet with {h.dot_num} records")
        return ImuPacket(h, records["gyro"][0].copy(), records["accel"][0].copy(), crc_ok)
    return PointPacket(h, records_to_points(records, h.data_type), point_times_ns(h), crc_ok)


def records_to_points(records: np.ndarray, data_type: int) -> np.ndarray:
    """(N,) structured records -> (N, 4) float32 x, y, z (m), reflectivity."""
    out = np.empty((len(records), 4), np.float32)
    if data_type == DATA_CARTESIAN_32:
        scale = 0.001
    elif data_type == DATA_CARTESIAN_16:
        scale = 0.01
    else:
        r = records["depth"].astype(np.float32) * 0.001
        theta = np.radians(records["zenith"].astype(np.float32) * 0.01)
        phi = np.radians(records["azimuth"].astype(np.float32) * 0.01)
        sin_t = np.sin(theta)
        out[:, 0], out[:, 1], out[:, 2] = r * sin_t * np.cos(phi), r * sin_t * np.sin(phi), r * np.cos(theta)
        out[:, 3] = records["reflectivity"]
        return out
    out[:, 0], out[:, 1], out[:, 2] = records["x"], records["y"], records["z"]
    out[:, :3] *= scale
    out[:, 3] = records["reflectivity"]
    return out


def point_times_ns(h: PacketHeader) -> np.ndarray:
    """(dot_num,) int64: the first point at ``timestamp_ns``, the last ``time_interval`` later."""
    span_ns = h.time_interval_0p1us * 100
    steps = np.arange(h.dot_num, dtype=np.int64)
    return h.timestamp_ns + (steps * span_ns) // max(h.dot_num - 1, 1)


def encode_packet(data_type: int, records: np.ndarray, timestamp_ns: int, time_interval_0p1us: int,
                  udp_cnt: int = 0, frame_cnt: int = 0, time_type: int = 0) -> bytes:
    """Build a datagram from structured ``records`` of ``POINT_DTYPES[data_type]`` (what the lidar sends)."""
    body = np.ascontiguousarray(records, POINT_DTYPES[data_type]).tobytes()
    length = HEADER_SIZE + len(body)
    head = HEADER.pack(0, length, time_interval_0p1us, len(records), udp_cnt & 0xFFFF, frame_cnt & 0xFF,
                       data_type, time_type, bytes(12), 0, timestamp_ns)
    crc = zlib.crc32(head[CRC32_START:] + body)
    return HEADER.pack(0, length, time_interval_0p1us, len(records), udp_cnt & 0xFFFF, frame_cnt & 0xFF,
                       data_type, time_type, bytes(12), crc, timestamp_ns) + body


def points_to_records(xyz_m: np.ndarray, reflectivity: np.ndarray, data_type: int) -> np.ndarray:
    """(N, 3) metres + (N,) reflectivity -> structured records of ``data_type`` (1, 2 or 3)."""
    rec = np.zeros(len(xyz_m), POINT_DTYPES[data_type])
    rec["reflectivity"] = reflectivity
    if data_type == DATA_SPHERICAL:
        r = np.linalg.norm(xyz_m, axis=1)
        rec["depth"] = np.round(r * 1000)
        rec["zenith"] = np.round(np.degrees(np.arccos(np.clip(xyz_m[:, 2] / np.maximum(r, 1e-9), -1, 1))) * 100)
        rec["azimuth"] = np.round(np.degrees(np.arctan2(xyz_m[:, 1], xyz_m[:, 0])) % 360 * 100) % 36000
    else:
        scale = 1000.0 if data_type == DATA_CARTESIAN_32 else 100.0
        for i, axis in enumerate("xyz"):
            rec[axis] = np.round(xyz_m[:, i] * scale)
    return rec


# --- command frames -------------------------------------------------------------------------


@dataclass(frozen=True)
class Command:
    seq: int
    cmd_id: int
    cmd_type: int
    sender: int
    data: bytes


def crc16(b: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF)."""
    return binascii.crc_hqx(b, 0xFFFF)


def encode_command(cmd_id: int, data: bytes = b"", seq: int = 0, cmd_type: int = CMD_REQUEST,
                   sender: int = SENDER_HOST) -> bytes:
    length = COMMAND_SIZE + len(data)
    head = COMMAND.pack(SOF, 0, length, seq, cmd_id, cmd_type, sender, bytes(6), 0, 0)
    head16 = head[:18] + struct.pack("<H", crc16(head[:18])) + struct.pack("<I", zlib.crc32(data))
    return head16 + data


def decode_command(buf: bytes) -> Command:
    """Parse and check one command frame; raises ``PacketError`` on a bad frame."""
    if len(buf) < COMMAND_SIZE:
        raise PacketError(f"truncated command ({len(buf)} bytes)")
    sof, _, length, seq, cmd_id, cmd_type, sender, _, c16, c32 = COMMAND.unpack_from(buf)
    if sof != SOF:
        raise PacketError(f"bad start of frame 0x{sof:02x}")
    if length != len(buf):
        raise PacketError(f"command length {length} != datagram {len(buf)}")
    if crc16(buf[:18]) != c16:
        raise PacketError("command header crc16 mismatch")
    data = bytes(buf[COMMAND_SIZE:length])
    if zlib.crc32(data) != c32:
        raise PacketError("command data crc32 mismatch")
    return Command(seq, cmd_id, cmd_type, sender, data)


def encode_key_values(items: list[tuple[int, bytes]]) -> bytes:
    """Set-parameters payload: key_num u16, reserved u16, then {key u16, length u16, value}."""
    out = struct.pack("<HH", len(items), 0)
    for key, value in items:
        out += struct.pack("<HH", key, len(value)) + value
    return out


def decode_key_values(data: bytes) -> list[tuple[int, bytes]]:
    if len(data) < 4:
        raise PacketError("truncated key/value list")
    count, _ = struct.unpack_from("<HH", data)
    items, offset = [], 4
    for _ in range(count):
        if offset + 4 > len(data):
            raise PacketError("truncated key/value item")
        key, size = struct.unpack_from("<HH", data, offset)
        value = data[offset + 4: offset + 4 + size]
        if len(value) != size:
            raise PacketError("truncated key/value value")
        items.append((key, value))
        offset += 4 + size
    return items


def host_ip_value(ip: str, host_port: int, lidar_port: int) -> bytes:
    """The value of keys 0x0006/0x0007: host ip (4 bytes), host port u16, lidar source port u16."""
    return bytes(int(p) for p in ip.split(".")) + struct.pack("<HH", host_port, lidar_port)


DISCOVERY_ACK = struct.Struct("<BB16s4BH")
"""Discovery ack payload: ret_code, dev_type, serial (16 chars), lidar ip, command port."""


def encode_discovery_ack(serial: str, ip: str, cmd_port: int, dev_type: int = DEVICE_TYPE_MID360) -> bytes:
    return DISCOVERY_ACK.pack(0, dev_type, serial.encode()[:16].ljust(16, b"\0"),
                              *(int(p) for p in ip.split(".")), cmd_port)


def decode_discovery_ack(data: bytes) -> dict:
    if len(data) < DISCOVERY_ACK.size:
        raise PacketError("truncated discovery ack")
    ret, dev, serial, a, b, c, d, port = DISCOVERY_ACK.unpack_from(data)
    return {"ret_code": ret, "dev_type": dev, "serial": serial.rstrip(b"\0").decode(errors="replace"),
            "ip": f"{a}.{b}.{c}.{d}", "cmd_port": port}
