"""The MID-360 receiver against a fake lidar speaking the SDK2 protocol on 127.0.0.1."""

import dataclasses
import struct
import time

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.hal.fakes.mid360_sender import PACKET_SPAN_NS, Mid360Sender
from ovnav.hal.livox import protocol as lp
from ovnav.hal.livox.mid360 import FrameAssembler, Mid360Lidar


def wait_until(predicate, timeout_s=2.0):
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.01)
    return predicate()


@pytest.mark.parametrize("data_type,packet_bytes", [(1, 1380), (2, 804), (3, 996)])
def test_frames_have_the_right_point_counts(lidar_config, data_type, packet_bytes):
    config = dataclasses.replace(lidar_config, point_data_type=data_type)
    with Mid360Sender("127.0.0.1", config.discovery_port, config.lidar_command_port) as sender:
        lidar = Mid360Lidar(config)
        lidar.connect()
        try:
            assert lidar.device["serial"] == "47MDL9N0012"
            assert sender.point_data_type == data_type and sender.work_mode == lp.WORK_MODE_SAMPLING
            assert sender.host == ("127.0.0.1", config.host_point_port)
            sender.send_packets(450)  # 450 packets * 480 us = 216 ms: two complete frames
            frames = [lidar.read(2.0), lidar.read(2.0)]
            assert wait_until(lambda: lidar.stats.packets == 450)
        finally:
            lidar.disconnect()
    records = lp.points_to_records(np.ones((96, 3)), np.zeros(96), data_type)
    assert len(lp.encode_packet(data_type, records, 0, 4750)) == packet_bytes
    # 200 k points/s -> 20 000 points in each 100 ms frame
    assert [len(f.points) for f in frames] == [20000, 20000]
    assert frames[1].start_ns - frames[0].start_ns == 100_000_000
    assert lidar.stats.imu_packets == 45
    assert lidar.latest_imu.accel_g[2] == pytest.approx(1.0)
    assert lidar.stats.bad_packets == 0 and lidar.stats.crc_mismatches == 0 and lidar.stats.lost_packets == 0
    # the synthetic room is 6 m wide: no point lies beyond its corners
    horizontal_m = np.linalg.norm(frames[0].points[:, :2], axis=1)
    assert horizontal_m.max() < 3.0 * np.sqrt(2) + 0.1
    assert horizontal_m.min() > 0.0


def test_malformed_and_truncated_packets_are_counted_not_fatal(lidar_config):
    with Mid360Sender("127.0.0.1", lidar_config.discovery_port, lidar_config.lidar_command_port) as sender:
        lidar = Mid360Lidar(lidar_config)
        lidar.connect()
        try:
            good = sender.next_packet()
            bad_version = bytes([7]) + good[1:]
            wrong_type = good[:10] + bytes([9]) + good[11:]
            corrupted_crc = good[:40] + bytes([good[40] ^ 0xFF]) + good[41:]
            for datagram in (b"", good[:20], good[:700], bad_version, wrong_type, good + b"xx", b"\xff" * 36):
                sender.send_raw(datagram)
            sender.send_raw(good[:30], imu=True)
            sender.send_raw(corrupted_crc)
            assert wait_until(lambda: lidar.stats.bad_packets == 8 and lidar.stats.packets == 1)
            sender.send_packets(300)
            frame = lidar.read(2.0)
        finally:
            lidar.disconnect()
    assert lidar.stats.crc_mismatches == 1
    assert lidar.stats.bad_reasons["truncated header"] == 3
    assert len(frame.points) > 0


def test_command_frames_are_checked():
    frame = lp.encode_command(lp.CMD_SET_PARAMS, lp.encode_key_values([(lp.KEY_WORK_MODE, b"\x01")]), seq=3)
    assert len(frame) == 24 + 9
    assert struct.unpack_from("<H", frame, 18)[0] == lp.crc16(frame[:18])
    assert lp.decode_key_values(lp.decode_command(frame).data) == [(lp.KEY_WORK_MODE, b"\x01")]
    with pytest.raises(lp.PacketError, match="crc16"):
        lp.decode_command(frame[:5] + b"\x09" + frame[6:])
    with pytest.raises(lp.PacketError, match="crc32"):
        lp.decode_command(frame[:-1] + b"\x02")
    assert lp.crc16(b"123456789") == 0x29B1  # the CRC-16/CCITT-FALSE check value


def test_frame_assembler_splits_inside_a_packet():
    assembler = FrameAssembler(period_ns=1000)
    points = np.arange(40, dtype=np.float32).reshape(10, 4)
    done = assembler.add(points, np.arange(10, dtype=np.int64) * 250)  # t = 0 .. 2250 ns
    assert [(start, len(p)) for start, p in done] == [(0, 4), (1000, 4)]
    done = assembler.add(points[:1], np.array([5200]))  # a gap: frames 2000-2999 closes, empty ones skipped
    assert [(start, len(p)) for start, p in done] == [(2000, 2)]


def test_discovery_timeout_says_what_to_check(lidar_config):
    lidar = Mid360Lidar(lidar_config, connect_timeout_s=0.2)
    with pytest.raises(UserError, match="did not answer"):
        lidar.connect()


def test_packet_timing_matches_the_point_rate():
    assert PACKET_SPAN_NS == 480_000
