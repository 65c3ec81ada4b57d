"""The Create 3's sensors respond: bumper zones against a wall, cliff over an edge, IR near a wall,
IMU at rest and turning, wheel encoders."""

import math

import numpy as np
import pytest

from ovnav.sim import robot
from ovnav.sim.actions import Action
from ovnav.sim.world import World

WALL_SCENE = """<mujoco>
  <worldbody>
    <light pos="0 0 3"/>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <geom name="wall" type="box" size="0.05 3 0.5" pos="{x} 0 0.5"/>
  </worldbody>
</mujoco>"""

LEDGE_SCENE = """<mujoco>
  <worldbody>
    <light pos="0 0 3"/>
    <geom name="ledge" type="box" size="1 1 0.1" pos="{x} 0 -0.1"/>
    <geom name="basement" type="plane" size="5 5 0.1" pos="0 0 -0.5"/>
  </worldbody>
</mujoco>"""


def scene_world(tmp_path, text: str) -> World:
    path = tmp_path / "scene.xml"
    path.write_text(text)
    return World(path)


@pytest.mark.parametrize(
    "bearing_deg, zone",
    [(0, "bump_front_center"), (-30, "bump_front_right"), (-60, "bump_right"), (30, "bump_front_left"),
     (60, "bump_left")],
)
def test_bumper_zone_matches_the_side_that_hits(tmp_path, bearing_deg, zone):
    world = scene_world(tmp_path, WALL_SCENE.format(x=0.65))
    # The wall lies at world +x; it is at bearing -yaw in the robot frame.
    world.reset(0.4, 0.0, math.radians(-bearing_deg))
    for _ in range(200):
        world.set_twist(0.1 * math.cos(math.radians(bearing_deg)), 0.0)
        world.step(0.02)
        if any(world.sensors().bump):
            break
    assert world.sensors().bumped_zones == (zone,)


def test_bumper_is_released_away_from_walls():
    assert World().sensors().bumped_zones == ()


def test_cliff_sensors_see_the_edge(tmp_path):
    # The ledge ends 0.145 m ahead of the robot: caster (0.125) on it, front cliff sensors (0.16) past it.
    world = scene_world(tmp_path, LEDGE_SCENE.format(x=0.145 - 1.0))
    readings = world.sensors()
    assert readings.cliff == (True, True, False, False)
    assert readings.cliff_range_m[2:] == pytest.approx([robot.CLIFF_SENSOR_HEIGHT_M] * 2, abs=2e-3)
    assert np.all(readings.cliff_range_m[:2] > 0.4)
    assert World().sensors().cliff == (False,) * 4


def test_ir_sensors_range_a_wall_ahead(tmp_path):
    face_x_m = 0.154 + 0.1  # 0.1 m ahead of the front-centre IR sensor
    world = scene_world(tmp_path, WALL_SCENE.format(x=face_x_m + 0.05))
    ranges = world.sensors().ir_range_m
    center = robot.IR_SITES.index(robot.name("ir_front_center"))
    assert ranges[center] == pytest.approx(0.1, abs=2e-3)
    assert ranges[center - 1] == pytest.approx(ranges[center + 1], abs=1e-6)
    assert ranges[center - 1] > ranges[center]
    assert math.isinf(ranges[0]) and math.isinf(ranges[-1]), "side sensors face away from the wall"
    assert World().sensors().ir_detects == (False,) * 7


def test_imu_and_encoders():
    world = World()
    rest = world.sensors()
    assert rest.accel_mps2 == pytest.approx([0, 0, 9.81], abs=0.05)
    assert rest.gyro_radps == pytest.approx([0, 0, 0], abs=1e-3)
    ticks0 = rest.wheel_ticks
    world.execute(Action.MOVE_FORWARD)
    ticks = world.sensors().wheel_ticks
    expected = 0.25 / (2 * math.pi * robot.WHEEL_RADIUS_M) * robot.ENCODER_TICKS_PER_REV
    assert ticks[0] - ticks0[0] == pytest.approx(expected, rel=0.02)
    assert ticks[1] - ticks0[1] == pytest.approx(expected, rel=0.02)
    world.set_twist(0.0, 1.0)
    world.step(0.4)
    turning = world.sensors()
    assert turning.gyro_radps[2] == pytest.approx(1.0, abs=0.05)
    assert turning.wheel_speed_radps[0] < 0 < turning.wheel_speed_radps[1]
