"""The real backend's Create 3 link against a fake Create 3 participant on loopback (real Cyclone DDS)."""

import time

import pytest

from ovnav.hal.config import Create3Config, RobotConfig
from ovnav.hal.create3 import messages as m
from ovnav.hal.create3.dds import Create3Link
from ovnav.hal.fakes.create3_dds import FakeCreate3, FakeCreate3Params
from ovnav.hal.real_robot import RealRobot


def robot_config(domain_id: int, namespace: str = "") -> RobotConfig:
    return RobotConfig().with_overrides(
        create3={"domain_id": domain_id, "namespace": namespace, "network_interface": "lo"},
        zedx={"enabled": False}, mid360={"enabled": False})


def test_type_names_and_topics_match_ros2():
    assert m.Twist.__idl_typename__ == "geometry_msgs::msg::dds_::Twist_"
    assert m.Odometry.__idl_typename__ == "nav_msgs::msg::dds_::Odometry_"
    assert m.HazardDetectionVector.__idl_typename__ == "irobot_create_msgs::msg::dds_::HazardDetectionVector_"
    assert m.BatteryState.__idl_typename__ == "sensor_msgs::msg::dds_::BatteryState_"
    assert m.dds_topic("", "cmd_vel") == "rt/cmd_vel"
    assert m.dds_topic("/robot1/", "odom") == "rt/robot1/odom"
    # plain CDR: a zero Twist is a 4-byte encapsulation header + 6 doubles
    assert len(m.Twist().serialize()) == 4 + 48


def test_odom_moves_and_cmd_vel_rate_and_zero_on_exit(domain_id):
    with FakeCreate3(domain_id, namespace="c3") as fake:
        with RealRobot(robot_config(domain_id, "c3")) as robot:
            assert robot.base.wait_for("odom", 5.0)
            t0 = time.monotonic()
            sent = []
            while time.monotonic() - t0 < 1.2:
                sent.append(robot.send_action({"linear_mps": 0.5, "angular_radps": 0.0}))
                time.sleep(0.2)
            obs = robot.get_observation()
        time.sleep(0.2)
        # clipped to the robot's 0.306 m/s before sending
        assert all(a["linear_mps"] == pytest.approx(0.306) for a in sent)
        assert max(v for _, v, _ in fake.received) == pytest.approx(0.306)
        assert 0.15 < obs["odom.x_m"] < 0.45
        assert obs["odom.y_m"] == pytest.approx(0.0, abs=1e-6)
        assert obs["battery_fraction"] == pytest.approx(0.87)
        # re-published at >= 10 Hz although the policy sent only at 5 Hz
        times = [t for t, v, _ in fake.received if t - t0 < 1.0 and v > 0]
        assert len(times) >= 10
        assert fake.received[-1][1:] == (0.0, 0.0)


def test_hazards_arrive_and_bump_backs_off(domain_id):
    params = FakeCreate3Params(arena_half_m=0.5)
    with FakeCreate3(domain_id, params=params) as fake:
        with RealRobot(robot_config(domain_id)) as robot:
            assert robot.base.wait_for("odom", 5.0)
            deadline = time.monotonic() + 4.0
            while not robot.get_observation()["hazard.bump"] and time.monotonic() < deadline:
                robot.send_action({"linear_mps": 0.3, "angular_radps": 0.0})
                time.sleep(0.05)
            obs = robot.get_observation()
            assert obs["hazard.bump"]
            assert (m.HAZARD_BUMP, "bump_front_center") in obs["hazards"]
            sent = robot.send_action({"linear_mps": 0.3, "angular_radps": 0.0})
            assert sent["linear_mps"] == pytest.approx(-0.14)
            time.sleep(0.3)
            assert fake.last_command()[1] == pytest.approx(-0.14)
            assert robot.get_observation()["odom.linear_mps"] < 0
        assert ("backoff" in [what for _, what in robot.guard.events])


def test_ir_intensity_rises_near_a_wall(domain_id):
    with FakeCreate3(domain_id, params=FakeCreate3Params(arena_half_m=0.3)):
        link = Create3Link(Create3Config(domain_id=domain_id, network_interface="lo"))
        link.connect()
        try:
            assert link.wait_for("ir_intensity", 5.0)
            state = link.state()
        finally:
            link.disconnect()
    assert len(state.ir_intensity) == 7
    assert state.ir_intensity.max() > 0


def test_watchdog_zeroes_a_stalled_policy_and_a_stalled_odometry(domain_id):
    with FakeCreate3(domain_id) as fake:
        robot = RealRobot(robot_config(domain_id))
        with robot:
            robot.send_action({"linear_mps": 0.2, "angular_radps": 0.0})
            time.sleep(0.3)
            assert fake.last_command()[1] == pytest.approx(0.2)
            time.sleep(0.6)  # the policy says nothing for > 0.5 s
            assert fake.last_command()[1:] == (0.0, 0.0)
            assert robot.last_command.reason == "policy stalled"
            robot.send_action({"linear_mps": 0.2, "angular_radps": 0.0})
            fake.stop()  # the robot's odometry goes silent
            time.sleep(0.8)
            assert robot.send_action({"linear_mps": 0.2, "angular_radps": 0.0})["linear_mps"] == 0.0
            assert robot.last_command.reason == "odom stalled"


def test_an_exception_in_the_loop_still_ends_with_zero(domain_id):
    with FakeCreate3(domain_id) as fake:
        with pytest.raises(RuntimeError, match="policy crashed"):
            with RealRobot(robot_config(domain_id)) as robot:
                robot.send_action({"linear_mps": 0.25, "angular_radps": 1.0})
                time.sleep(0.2)
                raise RuntimeError("policy crashed")
        time.sleep(0.1)
        assert fake.last_command()[1:] == (0.0, 0.0)
