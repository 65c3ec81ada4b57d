"""Discrete actions on the simulated Create 3: accuracy on the shipped floor, blocked moves are
collisions without sliding, STOP, camera tilt."""

import math

import mujoco
import numpy as np
import pytest

from ovnav.scenes.library import shipped_scenes
from ovnav.scenes.occupancy import occupancy_grid
from ovnav.sim import robot
from ovnav.sim.actions import FORWARD_STEP_M, TILT_STEP_DEG, TURN_STEP_DEG, Action
from ovnav.sim.motion import MotionConfig, execute
from ovnav.sim.odometry import wrap_angle
from ovnav.sim.world import World

WALL_SCENE = """<mujoco>
  <worldbody>
    <light pos="0 0 3"/>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <geom name="wall" type="box" size="0.05 3 0.5" pos="{x} 0 0.5"/>
  </worldbody>
</mujoco>"""


def wall_world(tmp_path, face_x_m: float) -> World:
    """A world with a wall whose face (toward the origin) is the plane x = face_x_m."""
    path = tmp_path / "wall.xml"
    path.write_text(WALL_SCENE.format(x=face_x_m + 0.05))
    return World(path)


def _moved(before, after) -> tuple[float, float]:
    return math.hypot(after[0] - before[0], after[1] - before[1]), math.degrees(wrap_angle(after[2] - before[2]))


def test_forward_and_turns_are_accurate_on_the_shipped_floor():
    world = World()
    for action in [Action.MOVE_FORWARD, Action.TURN_LEFT, Action.MOVE_FORWARD, Action.TURN_RIGHT,
                   Action.TURN_RIGHT, Action.MOVE_FORWARD, Action.TURN_LEFT]:
        before = world.pose()
        result = world.execute(action)
        distance_m, turn_deg = _moved(before, world.pose())
        assert not result.collided
        if action == Action.MOVE_FORWARD:
            assert distance_m == pytest.approx(FORWARD_STEP_M, abs=0.01)
            assert abs(turn_deg) < 1.0
        else:
            sign = 1 if action == Action.TURN_LEFT else -1
            assert turn_deg == pytest.approx(sign * TURN_STEP_DEG, abs=1.0)
            assert distance_m < 0.01
        assert 0.3 < result.duration_s < 2.0
        assert result.moved_m == pytest.approx(distance_m if action == Action.MOVE_FORWARD else 0, abs=0.005)


def _two_shipped_scenes():
    """The hand-written studio and one generated apartment."""
    scenes = sorted(shipped_scenes())
    studio = [path for path in scenes if path.name == "studio.xml"]
    generated = [path for path in scenes if path.name != "studio.xml"]
    assert studio and generated, "the scenes folder must ship the studio and generated apartments"
    return [studio[0], generated[0]]


@pytest.mark.parametrize("scene_index", [0, 1])
def test_actions_are_accurate_in_shipped_scenes(scene_index):
    world = World(_two_shipped_scenes()[scene_index])
    grid = occupancy_grid(world.model, exclude_geoms=_robot_geoms(world))
    rows, cols = np.nonzero(grid.navigable)
    rng = np.random.default_rng(0)
    cell = rng.integers(len(rows))
    world.reset(*grid.cell_to_world(rows[cell], cols[cell]), rng.uniform(-math.pi, math.pi))
    for action in rng.choice([Action.MOVE_FORWARD, Action.MOVE_FORWARD, Action.TURN_LEFT, Action.TURN_RIGHT], 30):
        before = world.pose()
        result = world.execute(action)
        distance_m, turn_deg = _moved(before, world.pose())
        if result.collided:
            continue
        if action == Action.MOVE_FORWARD:
            assert distance_m == pytest.approx(FORWARD_STEP_M, abs=0.01)
        else:
            assert abs(turn_deg) == pytest.approx(TURN_STEP_DEG, abs=1.0)


def _robot_geoms(world: World) -> list[int]:
    return [g for g in range(world.model.ngeom) if world.model.geom(g).name.startswith(robot.ROBOT_PREFIX)]


def test_blocked_forward_is_a_collision_and_stops_at_the_wall(tmp_path):
    world = wall_world(tmp_path, face_x_m=0.6)
    results = [world.execute(Action.MOVE_FORWARD) for _ in range(3)]
    assert [r.collided for r in results] == [False, True, True]
    assert [r.bumped for r in results] == [False, True, True]  # the policy's bump input
    assert results[1].moved_m < 0.2
    assert results[2].moved_m == pytest.approx(0.0, abs=0.002)
    front_x = world.pose()[0] + robot.BODY_RADIUS_M
    assert 0.59 < front_x <= 0.6 + 1e-3, "stops at the wall without pushing into it"


def test_blocked_forward_does_not_slide_along_the_wall(tmp_path):
    world = wall_world(tmp_path, face_x_m=0.6)
    world.reset(0.0, 0.0, math.radians(45))
    results = [world.execute(Action.MOVE_FORWARD) for _ in range(5)]
    assert any(r.collided for r in results)
    hit = next(i for i, r in enumerate(results) if r.collided)
    x, y, yaw = world.pose()
    assert all(r.collided for r in results[hit:])
    along_heading_m = (x * math.cos(math.radians(45)) + y * math.sin(math.radians(45)))
    sideways_m = -x * math.sin(math.radians(45)) + y * math.cos(math.radians(45))
    assert abs(sideways_m) < 0.01, "no sliding along the wall"
    assert along_heading_m < 0.25 * (hit + 1)
    assert math.degrees(yaw) == pytest.approx(45, abs=0.5)
    assert x + robot.BODY_RADIUS_M <= 0.6, "stops before touching"


def test_driving_into_a_wall_by_twist_stops_at_the_wall(tmp_path):
    world = wall_world(tmp_path, face_x_m=0.6)
    for _ in range(40):
        world.set_twist(0.3, 0.0)
        world.step(0.1)
    front_x = world.pose()[0] + robot.BODY_RADIUS_M
    assert 0.58 < front_x <= 0.6 + 1e-3, "the bump reflex stops the robot at the wall"
    assert world.sensors().bumped_zones == ("bump_front_center",)
    world.set_twist(-0.2, 0.0)
    world.step(0.4)
    assert world.pose()[0] + robot.BODY_RADIUS_M < front_x - 0.02, "backing away works"


def test_after_a_collision_the_robot_turns_and_backs_off(tmp_path):
    world = wall_world(tmp_path, face_x_m=0.6)
    while not world.execute(Action.MOVE_FORWARD).collided:
        pass
    before = world.pose()
    result = world.execute(Action.TURN_LEFT)
    assert not result.collided and not result.bumped
    assert _moved(before, world.pose())[1] == pytest.approx(TURN_STEP_DEG, abs=1.0)
    for _ in range(5):
        world.execute(Action.TURN_LEFT)
    assert not world.execute(Action.MOVE_FORWARD).collided, "the wall behind does not block"
    assert world.pose()[0] < 0.6 - robot.BODY_RADIUS_M - 0.2


def test_the_mast_is_blocked_by_an_overhang(tmp_path):
    path = tmp_path / "table.xml"
    path.write_text(
        '<mujoco><worldbody><light pos="0 0 3"/><geom name="floor" type="plane" size="5 5 0.1"/>'
        '<geom name="tabletop" type="box" size="0.5 1 0.1" pos="0.9 0 0.45"/></worldbody></mujoco>'
    )
    world = World(path)
    results = [world.execute(Action.MOVE_FORWARD) for _ in range(4)]
    assert [r.collided for r in results] == [False, True, True, True]
    housing = world.model.geom(robot.LIDAR_HOUSING)
    housing_front_x = world.data.geom_xpos[housing.id][0] + housing.size[0]
    assert 0.39 < housing_front_x <= 0.4 + 1e-3, "the lidar on the mast meets the table edge first"
    assert world.sensors().bumped_zones == (), "the bumper stays free under the table"


def test_turning_next_to_a_wall_works(tmp_path):
    world = wall_world(tmp_path, face_x_m=0.6)
    world.reset(0.6 - robot.BODY_RADIUS_M - 0.01, 0.0, 0.0)
    before = world.pose()
    result = world.execute(Action.TURN_LEFT)
    assert not result.collided
    assert _moved(before, world.pose())[1] == pytest.approx(TURN_STEP_DEG, abs=1.0)


def test_stop_and_tilt_do_not_move_the_base():
    world = World()
    before = world.pose()
    assert world.execute(Action.STOP).duration_s == 0.0
    assert world.execute(Action.LOOK_UP).collided is False
    assert world.tilt_deg == pytest.approx(TILT_STEP_DEG)
    world.execute(Action.LOOK_DOWN)
    world.execute(Action.LOOK_DOWN)
    assert world.tilt_deg == pytest.approx(-TILT_STEP_DEG)
    for _ in range(4):
        world.execute(Action.LOOK_DOWN)
    assert world.tilt_deg == pytest.approx(-robot.TILT_LIMIT_DEG)
    assert world.pose() == pytest.approx(before, abs=1e-6)


def test_tilt_turns_the_camera_view_up():
    world = World()
    cam = world.model.camera(world.camera_name).id
    view = lambda: -world.data.cam_xmat[cam].reshape(3, 3)[:, 2]  # noqa: E731 (the camera looks along -z)
    mujoco.mj_forward(world.model, world.data)
    assert view() == pytest.approx([1, 0, 0], abs=2e-3)  # the base rests 0.03 deg nose down
    world.execute(Action.LOOK_UP)
    mujoco.mj_forward(world.model, world.data)
    pitch = math.degrees(math.asin(view()[2]))
    assert pitch == pytest.approx(TILT_STEP_DEG, abs=0.1)


class _FakeBase:
    """A robot whose odometry moves by ``step_m`` / ``step_rad`` per control period, whatever it is told."""

    control_period_s = 0.05

    def __init__(self, step_m: float = 0.0, step_rad: float = 0.0):
        self.pose = [0.0, 0.0, 0.0]
        self.step = (step_m, step_rad)
        self.time = 0.0
        self.halts = 0

    def odometry_pose(self):
        return tuple(self.pose)

    def odometry_speed(self):
        return self.step[0] / self.control_period_s, self.step[1] / self.control_period_s

    def drive(self, v_mps, omega_radps):
        self.time += self.control_period_s
        self.pose[0] += self.step[0]
        self.pose[2] += self.step[1]
        return False

    def halt(self):
        self.halts += 1

    def bumper_pressed(self):
        return False

    def now_s(self):
        return self.time


@pytest.mark.parametrize("step_m", [0.0, -0.002])
def test_a_forward_move_without_progress_is_a_collision(step_m):
    base = _FakeBase(step_m=step_m)
    result = execute(base, Action.MOVE_FORWARD)
    assert result.collided and base.halts >= 1
    assert result.duration_s <= MotionConfig().stall_window_s + MotionConfig().settle_max_s + 0.11


def test_a_stalled_turn_is_a_collision():
    base = _FakeBase(step_rad=-0.001)
    assert execute(base, Action.TURN_LEFT).collided
