"""Wheel odometry: exact dead reckoning from ticks, seeded noise, and agreement with ground truth."""

import math

import numpy as np
import pytest

from ovnav.sim import robot
from ovnav.sim.actions import Action
from ovnav.sim.odometry import OdometryNoise, WheelOdometry, wrap_angle
from ovnav.sim.world import World

TICKS_PER_M = robot.ENCODER_TICKS_PER_REV / (2 * math.pi * robot.WHEEL_RADIUS_M)


def test_straight_ticks_integrate_to_a_line():
    odometry = WheelOdometry()
    odometry.reset((1.0, 2.0, math.pi / 2), (100, -50))
    ticks = round(TICKS_PER_M)
    odometry.update((100 + ticks, -50 + ticks), dt_s=1.0)
    x, y, yaw = odometry.pose()
    assert (x, y, yaw) == pytest.approx((1.0, 2.0 + ticks / TICKS_PER_M, math.pi / 2))
    assert odometry.v_mps == pytest.approx(ticks / TICKS_PER_M)


def test_opposite_ticks_turn_in_place():
    odometry = WheelOdometry()
    quarter_turn_ticks = round(math.pi / 2 * robot.WHEEL_SEPARATION_M / 2 * TICKS_PER_M)
    for step in range(1, 11):
        ticks = round(quarter_turn_ticks * step / 10)
        odometry.update((-ticks, ticks), 0.1)
    x, y, yaw = odometry.pose()
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert yaw == pytest.approx(quarter_turn_ticks / TICKS_PER_M / (robot.WHEEL_SEPARATION_M / 2))
    assert yaw == pytest.approx(math.pi / 2, abs=0.005)


def test_noise_is_seeded_and_drifts():
    def drive(seed: int) -> tuple[float, float, float]:
        odometry = WheelOdometry(OdometryNoise(slip_std=0.02, noise_std=0.05), seed=seed)
        odometry.reset((0.0, 0.0, 0.0), (0, 0))
        for step in range(1, 101):
            odometry.update((step * 20, step * 20), 0.05)
        return odometry.pose()

    assert drive(3) == drive(3)
    assert drive(3) != drive(4)
    x, y, yaw = drive(3)
    assert abs(yaw) > 1e-4, "slip makes a straight drive curve"
    assert x == pytest.approx(2000 / TICKS_PER_M, rel=0.1)


def test_odometry_follows_ground_truth_without_noise():
    world = World()
    world.reset(1.0, -1.0, math.radians(30))
    for action in [Action.MOVE_FORWARD] * 2 + [Action.TURN_LEFT] * 3 + [Action.MOVE_FORWARD] * 2 + [Action.TURN_RIGHT]:
        world.execute(action)
    truth, odom = np.array(world.pose()), np.array(world.odometry())
    assert np.abs(truth[:2] - odom[:2]).max() < 0.01
    assert abs(math.degrees(wrap_angle(truth[2] - odom[2]))) < 1.0


def test_odometry_noise_in_the_world_is_seeded():
    def run(seed: int):
        world = World(seed=seed, odometry_noise=OdometryNoise(slip_std=0.03, noise_std=0.02))
        for action in [Action.MOVE_FORWARD, Action.TURN_LEFT, Action.MOVE_FORWARD]:
            world.execute(action)
        return world.odometry(), world.pose()

    (odom_a, pose_a), (odom_b, pose_b), (odom_c, _) = run(1), run(1), run(2)
    assert odom_a == odom_b and pose_a == pose_b
    assert odom_a != odom_c
