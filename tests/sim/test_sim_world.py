"""World composition: scenes with the robot attached under its prefix, labels, camera profiles,
user errors that name the file, shipped scenes, seeded determinism."""

import math

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.scenes.library import shipped_scenes
from ovnav.sim import robot
from ovnav.sim.actions import Action
from ovnav.sim.camera import PROFILES, CameraProfile
from ovnav.sim.compose import physics_warnings
from ovnav.sim.odometry import OdometryNoise
from ovnav.sim.world import World

LABELLED_SCENE = """<mujoco>
  <worldbody>
    <light pos="0 0 3"/>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="obj:chair:0" pos="2 0 0.4"><geom name="seat" type="box" size="0.2 0.2 0.4"/></body>
    <geom name="chassis" type="box" size="0.1 0.1 0.1" pos="-2 0 0.1"/>
  </worldbody>
</mujoco>"""


def test_robot_is_attached_under_its_prefix_next_to_scene_names(tmp_path):
    path = tmp_path / "scene.xml"
    path.write_text(LABELLED_SCENE)
    world = World(path)
    assert world.model.geom("chassis").id != world.model.geom(robot.CHASSIS).id
    assert world.model.opt.timestep == robot.TIMESTEP_S
    [chair] = world.labels.instances
    assert chair.category.key == "chair"
    robot_geoms = [g for g in range(world.model.ngeom) if world.model.geom(g).name.startswith(robot.ROBOT_PREFIX)]
    assert len(robot_geoms) >= 5 and not world.labels.geom_instance[robot_geoms].any()
    world.step(1.0)
    assert physics_warnings(world.data) == []


def test_reset_puts_the_wheels_on_a_raised_floor(tmp_path):
    path = tmp_path / "raised.xml"
    path.write_text(
        '<mujoco><worldbody><light pos="0 0 3"/><geom name="slab" type="box" size="3 3 0.05" pos="0 0 0"/>'
        "</worldbody></mujoco>"
    )
    world = World(path)
    world.reset(0.5, 0.5, 1.0)
    assert world.data.body(robot.BASE_BODY).xpos[2] == pytest.approx(0.05, abs=1e-3)
    start = world.pose()
    world.step(2.0)
    assert world.pose() == pytest.approx(start, abs=1e-3)
    assert physics_warnings(world.data) == []


def test_default_scene_is_the_robot_floor():
    world = World()
    assert world.scene_path is None
    assert world.camera_name == robot.CAMERA
    assert world.lidar_site == robot.LIDAR_SITE
    assert world.labels.instances == ()


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_camera_follows_the_profile(name):
    profile = PROFILES[name]
    world = World(camera=profile)
    cam = world.model.camera(world.camera_name)
    assert cam.fovy[0] == pytest.approx(profile.vfov_deg)
    assert world.data.cam_xpos[cam.id][2] == pytest.approx(profile.mount_height_m, abs=2e-3)
    assert world.model.vis.global_.offwidth >= profile.width_px
    assert world.model.vis.global_.offheight >= profile.height_px


def test_custom_camera_height_and_pitch():
    profile = CameraProfile("low", 320, 240, 90.0, mount_height_m=0.6, pitch_deg=-10.0)
    world = World(camera=profile)
    assert world.tilt_deg == pytest.approx(-10.0)
    cam = world.model.camera(world.camera_name).id
    view = -world.data.cam_xmat[cam].reshape(3, 3)[:, 2]
    assert math.degrees(math.asin(view[2])) == pytest.approx(-10.0, abs=0.1)
    assert world.data.cam_xpos[cam][2] == pytest.approx(0.6, abs=2e-3)


@pytest.mark.parametrize("height_m", [0.05, 0.46, 3.0])
def test_impossible_camera_heights_are_user_errors(height_m):
    with pytest.raises(UserError, match="mount height"):
        World(camera=CameraProfile("bad", 64, 48, 60.0, mount_height_m=height_m))


def test_missing_scene_file_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="nowhere.xml does not exist"):
        World(tmp_path / "nowhere.xml")


def test_malformed_scene_is_a_user_error(tmp_path):
    path = tmp_path / "broken.xml"
    path.write_text("<mujoco><worldbody><geom type='box' size='1 1 1'></worldbody>")
    with pytest.raises(UserError, match="broken.xml"):
        World(path)


def test_missing_asset_is_a_user_error(tmp_path):
    path = tmp_path / "mesh.xml"
    path.write_text(
        "<mujoco><asset><mesh name='m' file='gone.stl'/></asset>"
        "<worldbody><geom type='mesh' mesh='m'/></worldbody></mujoco>"
    )
    with pytest.raises(UserError, match=r"mesh.xml.*gone.stl"):
        World(path)


def test_every_shipped_scene_composes_and_steps():
    for path in shipped_scenes():
        world = World(path)
        world.step(1.0)
        assert physics_warnings(world.data) == [], path.name


def test_same_seed_same_world():
    def run(seed: int):
        world = World(seed=seed, odometry_noise=OdometryNoise(slip_std=0.01, noise_std=0.01))
        world.reset(0.2, 0.1, 0.3)
        for action in [Action.MOVE_FORWARD, Action.TURN_RIGHT, Action.MOVE_FORWARD]:
            world.execute(action)
        world.set_twist(0.2, 0.5)
        world.step(0.3)
        return np.array(world.pose()), np.array(world.odometry()), world.lidar_points()

    a, b = run(7), run(7)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)
    assert not np.array_equal(a[1], run(8)[1])
