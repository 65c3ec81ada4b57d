"""``platform run --backend real`` end to end against the fakes: Create 3 on DDS loopback, MID-360 on
UDP loopback, ZED X through a fake ``pyzed.sl``; every address comes from a robot config file."""

import json

import cv2
import numpy as np
import pytest

from ovnav.cli import main
from ovnav.hal.config import load_config
from ovnav.hal.fakes.create3_dds import FakeCreate3
from ovnav.hal.fakes.mid360_sender import Mid360Sender
from ovnav.hal.motion import execute_action
from ovnav.hal.real_robot import RealRobot
from ovnav.recording import topics as T
from ovnav.recording.reader import read_recording
from ovnav.sim.actions import Action


def write_config(path, domain_id, lidar) -> None:
    path.write_text(f"""
[create3]
domain_id = {domain_id}
network_interface = "lo"

[zedx]
resolution = "SVGA"

[mid360]
lidar_ip = "127.0.0.1"
host_ip = "127.0.0.1"
broadcast_ip = "127.0.0.1"
discovery_port = {lidar.discovery_port}
lidar_command_port = {lidar.lidar_command_port}
host_command_port = {lidar.host_command_port}
host_point_port = {lidar.host_point_port}
host_imu_port = {lidar.host_imu_port}
point_data_type = 3
""", encoding="utf-8")


def test_run_real_backend_end_to_end(tmp_path, domain_id, lidar_config, fake_pyzed, capsys):
    config_path = tmp_path / "robot.toml"
    write_config(config_path, domain_id, lidar_config)
    with FakeCreate3(domain_id) as robot_fake, \
            Mid360Sender("127.0.0.1", lidar_config.discovery_port, lidar_config.lidar_command_port) as lidar_fake:
        lidar_fake.start_streaming()
        code = main(["run", "--backend", "real", "--robot-config", str(config_path), "--policy", "random",
                     "--goal", "white box", "--max-steps", "4", "--segmenter", "none", "--seed", "3",
                     "--image-size", "90x160",
                     "--record", str(tmp_path / "real.mcap"), "--topdown", str(tmp_path / "map.png"),
                     "--quiet", "--json"])
        assert lidar_fake.point_data_type == 3
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["goals"][0]["goal"] == "white box"
    assert robot_fake.received and robot_fake.received[-1][1:] == (0.0, 0.0)
    moving = [r for r in robot_fake.received if r[1] != 0 or r[2] != 0]
    assert moving, "the policy's actions reached the robot as twists"
    rec = read_recording(tmp_path / "real.mcap")
    n = len(rec.topic(T.STEP))
    assert n >= 1 and len(rec.topic(T.RGB)) == n and len(rec.topic(T.LIDAR)) == n
    assert rec.topic(T.RGB)[0].message.format == "jpeg"
    cloud = np.frombuffer(rec.topic(T.LIDAR)[0].message.data, np.float32).reshape(-1, 4)
    assert len(cloud) > 1000  # 100 ms frames of 20 000 points (a frame may be partly dropped under load)
    assert (tmp_path / "map.png").is_file()
    camera = rec.topic(T.RUN)[0].message["camera"]
    assert camera["calibration"]["fx_px"] == 368.0  # from the (fake) ZED calibration
    assert camera["sim_profile"]["hfov_deg"] == pytest.approx(camera["calibration"]["hfov_deg"])
    # the default [zedx].crop_to = "ovon": the camera gives the centre 42 deg of its 960 x 600 frame, and
    # --image-size brings that to the policy's 90 x 160 frame before the policy and the log see it
    assert camera["crop_px"] == [338, 48, 283, 503] and camera["sim_profile"]["hfov_deg"] == pytest.approx(42, abs=0.1)
    jpeg = np.frombuffer(rec.topic(T.RGB)[0].message.data, np.uint8)
    assert cv2.imdecode(jpeg, cv2.IMREAD_COLOR).shape == (160, 90, 3)


def test_discrete_forward_is_closed_loop_on_real_odometry(domain_id):
    config = load_config().with_overrides(create3={"domain_id": domain_id, "network_interface": "lo"},
                                          zedx={"enabled": False}, mid360={"enabled": False})
    with FakeCreate3(domain_id) as fake, RealRobot(config) as robot:
        assert robot.base.wait_for("odom", 5.0)
        result, sent = execute_action(robot, Action.MOVE_FORWARD)
        turn, _ = execute_action(robot, Action.TURN_LEFT)
    assert result.moved_m == pytest.approx(0.25, abs=0.03)
    assert not result.collided
    assert max(t["linear_mps"] for t in sent) <= 0.306
    assert turn.turned_deg == pytest.approx(30, abs=4)
    assert fake.pose[0] == pytest.approx(0.25, abs=0.04)
    assert fake.received[-1][1:] == (0.0, 0.0)
