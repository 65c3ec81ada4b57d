"""Composing a scene with the Create 3: load the scene MJCF, attach the robot, fit the camera mast.

A scene is an MJCF file without the robot (floor, walls, lights, labelled objects). The robot from
``robots/create3/create3.xml`` is attached with the name prefix ``create3/`` at the world origin
(``World.reset`` places it). A scene that already attaches the robot under that prefix (such as
``robots/create3/scene.xml``) is used as it is. The physics options the robot's controllers are tuned
for (timestep, integrator) replace the scene's own.
"""

from pathlib import Path

import mujoco

from ovnav.errors import UserError
from ovnav.sim import robot
from ovnav.sim.camera import CameraProfile

_HOW_TO_FIX = "fix the file (it must be MuJoCo MJCF XML; asset paths are relative to the scene file)"


def _load_spec(path: Path) -> mujoco.MjSpec:
    if not path.is_file():
        raise UserError(
            f"scene file {path} does not exist; pass the path of an MJCF scene "
            "(shipped scenes: 'platform scenes list')"
        )
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as error:
        raise UserError(f"{path}: MuJoCo cannot read the scene: {error}; {_HOW_TO_FIX}") from None


def fit_camera(spec: mujoco.MjSpec, camera: CameraProfile) -> None:
    """Put the robot camera at the profile's height and field of view (and make the offscreen buffer
    large enough for its resolution); size the mast to carry it."""
    height_m = camera.mount_height_m
    if not 0.1 <= height_m <= 2.5:
        raise UserError(
            f"camera profile {camera.name!r}: mount height {height_m} m is outside 0.1-2.5 m; "
            "give the optical centre's height above the floor in metres"
        )
    lidar_lo, lidar_hi = robot.LIDAR_HEIGHT_M - 0.06, robot.LIDAR_HEIGHT_M + 0.06
    if lidar_lo < height_m < lidar_hi:
        raise UserError(
            f"camera profile {camera.name!r}: mount height {height_m} m puts the camera inside the lidar "
            f"housing on the mast ({lidar_lo:.2f}-{lidar_hi:.2f} m); choose a height outside that band"
        )
    cam = spec.camera(robot.CAMERA)
    cam.pos = [robot.CAMERA_X_M, 0.0, height_m]
    cam.fovy = camera.vfov_deg
    cam.resolution = [camera.width_px, camera.height_px]
    offscreen = spec.visual.global_
    offscreen.offwidth = max(offscreen.offwidth, camera.width_px)
    offscreen.offheight = max(offscreen.offheight, camera.height_px)
    housing = spec.geom(robot.CAMERA_HOUSING)
    housing.pos = [robot.CAMERA_HOUSING_X_M, 0.0, height_m]
    mast_top_m = max(height_m - 0.02, robot.LIDAR_HEIGHT_M + 0.03)
    spec.geom(robot.MAST).fromto = [robot.MAST_X_M, 0, robot.MAST_BOTTOM_M, robot.MAST_X_M, 0, mast_top_m]


def compose(scene_path: Path | None, camera: CameraProfile) -> tuple[mujoco.MjSpec, mujoco.MjModel]:
    """The scene at ``scene_path`` (None: the robot's own floor) with the robot, compiled."""
    path = robot.SCENE_XML if scene_path is None else Path(scene_path)
    spec = _load_spec(path)
    spec.option.timestep = robot.TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    if spec.body(robot.BASE_BODY) is None:
        robot_spec = mujoco.MjSpec.from_file(str(robot.ROBOT_XML))
        spec.worldbody.add_frame().attach_body(robot_spec.body("base"), robot.ROBOT_PREFIX, "")
    fit_camera(spec, camera)
    try:
        model = spec.compile()
    except ValueError as error:
        raise UserError(
            f"{path}: MuJoCo cannot compile the scene with the robot: {error}; {_HOW_TO_FIX}, "
            f"and keep names starting with {robot.ROBOT_PREFIX!r} for the robot"
        ) from None
    return spec, model


def physics_warnings(data: mujoco.MjData) -> list[str]:
    """Names of the MuJoCo warnings raised since the last reset (empty when clean)."""
    return [
        f"{name} (x{data.warning[warning].number})"
        for name, warning in mujoco.mjtWarning.__members__.items()
        if int(warning) < len(data.warning) and data.warning[int(warning)].number > 0
    ]
