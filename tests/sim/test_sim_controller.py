"""Base controller: twist clamping, acceleration limits and the 0.5 s command timeout, alone and on
the simulated robot."""

import pytest

from ovnav.sim import robot
from ovnav.sim.controller import TwistController
from ovnav.sim.world import World

DT = 0.01


def test_commands_are_clamped_to_the_speed_limits():
    controller = TwistController()
    assert controller.command(2.0, -5.0, now_s=0.0) == (robot.MAX_SPEED_MPS, -robot.MAX_ANGULAR_SPEED_RADPS)


def test_twist_ramps_at_the_acceleration_limits():
    controller = TwistController()
    controller.command(0.3, 1.0, now_s=0.0)
    v, omega = controller.update(now_s=DT, dt_s=DT)
    assert v == pytest.approx(robot.MAX_ACCEL_MPS2 * DT)
    assert omega == pytest.approx(robot.MAX_ANGULAR_ACCEL_RADPS2 * DT)
    for step in range(2, 100):
        v, omega = controller.update(now_s=step * DT / 10, dt_s=DT)
    assert (v, omega) == pytest.approx((0.3, 1.0))


def test_stale_command_decays_to_zero():
    controller = TwistController()
    controller.command(0.3, 0.0, now_s=0.0)
    steps = round(robot.CMD_TIMEOUT_S / DT)
    for step in range(1, steps):
        controller.update(step * DT, DT)
    assert controller.current[0] == pytest.approx(0.3)
    assert not controller.stale((steps - 1) * DT)
    assert controller.stale(steps * DT)
    now = (steps - 1) * DT
    for _ in range(round(0.3 / robot.MAX_ACCEL_MPS2 / DT) + 1):
        now += DT
        controller.update(now, DT)
    assert controller.current == (0.0, 0.0)


def test_halt_stops_hard_and_holds_new_commands_until_stopped():
    controller = TwistController()
    controller.command(0.3, 0.0, now_s=0.0)
    for step in range(1, 50):
        controller.update(step * DT, DT)
    controller.halt()
    controller.command(0.3, 0.0, now_s=0.5)
    v, _ = controller.update(0.5 + DT, DT)
    assert v == pytest.approx(0.3 - robot.HALT_DECEL_MPS2 * DT)
    steps = 1
    while controller.halting:
        controller.update(0.5 + DT * steps, DT)
        steps += 1
    assert steps == pytest.approx(0.3 / robot.HALT_DECEL_MPS2 / DT, abs=1)
    assert controller.current == (0.0, 0.0)
    v, _ = controller.update(0.5 + DT * (steps + 1), DT)
    assert v == pytest.approx(robot.MAX_ACCEL_MPS2 * DT), "then the held command ramps up as usual"


def _speed(world: World) -> float:
    return float(world.data.joint(robot.ROOT_JOINT).qvel[0])


def test_robot_speed_is_limited():
    world = World()
    peak = 0.0
    for _ in range(100):
        world.set_twist(1.0, 0.0)
        world.step(0.05)
        peak = max(peak, _speed(world))
    assert peak <= robot.MAX_SPEED_MPS * 1.02
    assert peak >= robot.MAX_SPEED_MPS * 0.97


def test_robot_acceleration_is_limited():
    world = World()
    world.set_twist(0.3, 0.0)
    world.step(0.2)
    assert _speed(world) == pytest.approx(robot.MAX_ACCEL_MPS2 * 0.2, abs=0.02)


def test_robot_stops_when_commands_stop():
    world = World()
    for _ in range(20):
        world.set_twist(0.3, 0.0)
        world.step(0.1)
    assert _speed(world) == pytest.approx(0.3, abs=0.01)
    world.step(0.3)
    assert _speed(world) == pytest.approx(0.3, abs=0.01), "a command holds until the timeout"
    world.step(0.1 + 0.3 / robot.MAX_ACCEL_MPS2 + 0.1)
    assert abs(_speed(world)) < 0.005
    x = world.pose()[0]
    world.step(1.0)
    assert world.pose()[0] == pytest.approx(x, abs=1e-3)
