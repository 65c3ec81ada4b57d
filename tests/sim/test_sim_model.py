"""The Create 3 MJCF: compiles alone and in its scene, steps without warnings, rests without drift,
and carries the documented geometry and masses."""

import math

import mujoco
import numpy as np
import pytest

from ovnav.sim import robot
from ovnav.sim.compose import physics_warnings
from ovnav.sim.world import World


def test_robot_alone_compiles_with_the_documented_physics():
    model = mujoco.MjModel.from_xml_path(str(robot.ROBOT_XML))
    assert model.opt.timestep == robot.TIMESTEP_S
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.nu == 2


def test_scene_steps_one_second_without_warnings():
    model = mujoco.MjModel.from_xml_path(str(robot.SCENE_XML))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, round(1.0 / model.opt.timestep))
    assert physics_warnings(data) == []
    assert data.body(robot.BASE_BODY).xpos[2] == pytest.approx(0.0, abs=1e-3)


def test_geometry_and_masses_match_the_constants():
    model = World().model
    left = model.body(robot.LEFT_WHEEL).pos
    right = model.body(robot.RIGHT_WHEEL).pos
    assert left[1] - right[1] == pytest.approx(robot.WHEEL_SEPARATION_M)
    assert left[2] == pytest.approx(robot.WHEEL_RADIUS_M)
    wheel = model.geom(robot.LEFT_WHEEL)
    assert wheel.size[0] == pytest.approx(robot.WHEEL_RADIUS_M)
    assert 2 * wheel.size[1] == pytest.approx(robot.WHEEL_WIDTH_M)
    assert model.body(robot.LEFT_WHEEL).mass[0] == pytest.approx(robot.WHEEL_MASS_KG)
    assert model.body(robot.BASE_BODY).mass[0] == pytest.approx(robot.BODY_MASS_KG)
    assert model.geom(robot.CHASSIS).size[0] == pytest.approx(robot.BODY_RADIUS_M)
    caster = model.geom(robot.name("caster"))
    assert caster.pos[0] == pytest.approx(robot.CASTER_X_M)
    assert caster.size[0] == pytest.approx(robot.CASTER_RADIUS_M)
    assert caster.priority[0] > 0 and caster.condim[0] == 1, "caster must be frictionless"
    for hull in robot.HULL_GEOMS:
        assert model.geom(hull).margin[0] == 0.0, "no force before touching"
        assert model.geom(hull).gap[0] == pytest.approx(robot.BUMPER_TRAVEL_M), "sensed before touching"


def test_no_drift_at_rest():
    world = World()
    world.reset(0.5, -0.3, math.radians(20))
    start = np.array(world.pose())
    world.step(10.0)
    end = np.array(world.pose())
    assert np.abs(end[:2] - start[:2]).max() < 1e-3
    assert abs(math.degrees(end[2] - start[2])) < 0.05
    assert world.odometry() == pytest.approx(tuple(start), abs=1e-9), "encoders must not count at rest"
    assert physics_warnings(world.data) == []
