"""The safety layer: limits, watchdog, hazard back-off, and SIGTERM ending with a zero twist on the wire."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from ovnav.errors import UserError
from ovnav.hal.config import SafetyConfig
from ovnav.hal.fakes.create3_dds import FakeCreate3
from ovnav.hal.safety import SafetyGuard, SpeedLimits


def test_speed_limits_and_max_speed():
    guard = SafetyGuard(SafetyConfig(), max_speed_mps=0.2)
    cmd = guard.request(1.0, -5.0, now_s=0.0)
    assert (cmd.linear_mps, cmd.angular_radps, cmd.reason) == (0.2, -1.9, "clipped")
    assert guard.request(-0.1, 0.5, now_s=0.1).reason == "ok"
    assert SpeedLimits.from_config(SafetyConfig(), max_speed_mps=5.0).max_linear_mps == 0.306
    with pytest.raises(UserError, match="max-speed"):
        SpeedLimits.from_config(SafetyConfig(), max_speed_mps=0.0)


def test_watchdog_zeroes_on_policy_or_sensor_stall():
    guard = SafetyGuard(SafetyConfig())
    guard.watch_sensor("odom", now_s=0.0)
    guard.observe(0.0, (), {"odom": 0.0})
    assert guard.request(0.2, 0.0, now_s=0.1).linear_mps == 0.2
    assert guard.decide(now_s=0.45).linear_mps == 0.2
    guard.observe(0.7, (), {"odom": 0.7})
    cmd = guard.decide(now_s=0.7)
    assert (cmd.linear_mps, cmd.reason) == (0.0, "policy stalled")
    guard.request(0.2, 0.0, now_s=0.8)
    cmd = guard.decide(now_s=1.3)
    assert (cmd.linear_mps, cmd.reason) == (0.0, "odom stalled")
    assert [what for _, what in guard.events] == ["policy stalled", "odom stalled"]


def test_bump_backs_off_then_refuses_forward():
    guard = SafetyGuard(SafetyConfig())
    guard.request(0.3, 0.0, now_s=0.0)
    guard.observe(0.1, ((1, "bump_front_center"),))
    cmd = guard.request(0.3, 0.5, now_s=0.1)
    assert (cmd.linear_mps, cmd.angular_radps, cmd.reason) == (-0.14, 0.0, "backoff")
    assert guard.decide(now_s=0.55).linear_mps == -0.14
    cmd = guard.request(0.3, 0.5, now_s=0.7)  # still pressed: may turn, not push on
    assert (cmd.linear_mps, cmd.angular_radps, cmd.reason) == (0.0, 0.5, "hazard")
    guard.observe(0.8, ())
    guard.observe(0.9, ((2, "cliff_front_left"),))
    assert guard.request(0.3, 0.0, now_s=0.9).reason == "backoff"


CHILD = textwrap.dedent("""
    import sys, time
    from ovnav.hal.config import RobotConfig
    from ovnav.hal.real_robot import RealRobot
    from ovnav.hal.safety import stop_on_signals
    config = RobotConfig().with_overrides(create3={"domain_id": int(sys.argv[1]), "network_interface": "lo"},
                                          zedx={"enabled": False}, mid360={"enabled": False})
    with stop_on_signals(), RealRobot(config) as robot:
        print("driving", flush=True)
        while True:
            robot.send_action({"linear_mps": 0.2, "angular_radps": 0.3})
            time.sleep(0.1)
""")


def test_sigterm_ends_with_zero_twist_seen_by_the_robot(domain_id):
    with FakeCreate3(domain_id) as fake:
        child = subprocess.Popen([sys.executable, "-c", CHILD, str(domain_id)], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True, env=dict(os.environ))
        try:
            assert child.stdout.readline().strip() == "driving"
            deadline = time.monotonic() + 10
            while not (fake.last_command() and fake.last_command()[1] > 0) and time.monotonic() < deadline:
                time.sleep(0.05)
            assert fake.last_command()[1:] == pytest.approx((0.2, 0.3))
            child.send_signal(signal.SIGTERM)
            _, stderr = child.communicate(timeout=10)
        finally:
            child.kill()
        time.sleep(0.1)
        assert child.returncode != 0 and "Terminated" in stderr
        assert fake.last_command()[1:] == (0.0, 0.0)
        assert fake.velocity[0] < 0.2


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_platform_run_stops_the_robot_on_signals(domain_id, tmp_path, sig, code):
    config = tmp_path / "robot.toml"
    config.write_text(f'[create3]\ndomain_id = {domain_id}\nnetwork_interface = "lo"\n'
                      "[zedx]\nenabled = false\n[mid360]\nenabled = false\n")
    command = [sys.executable, "-m", "ovnav", "run", "--backend", "real", "--robot-config", str(config),
               "--policy", "random", "--segmenter", "none", "--quiet", "--topdown", str(tmp_path / "map.png")]
    command += [arg for _ in range(30) for arg in ("--goal", "white box")]
    with FakeCreate3(domain_id) as fake:
        child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 20
            while time.monotonic() < deadline and not (fake.last_command() and any(fake.last_command()[1:])):
                time.sleep(0.02)
            assert fake.last_command() and any(fake.last_command()[1:]), "the robot never moved"
            child.send_signal(sig)
            _, stderr = child.communicate(timeout=15)
        finally:
            child.kill()
        time.sleep(0.1)
        assert child.returncode == code, stderr
        assert "Traceback" not in stderr
        assert fake.last_command()[1:] == (0.0, 0.0)
