"""The simulated robot in a scene: physics, base controller, odometry, actions, sensors and lidar.

``World`` composes a scene MJCF with the Create 3 (``ovnav.sim.compose``), runs the base controller
at ``robot.CONTROL_PERIOD_S`` (each tick: twist limits -> wheel velocity actuators -> physics ->
encoders -> odometry) and offers two ways to drive:

- ``execute(action)``: one discrete action, closed loop on odometry (``ovnav.sim.motion``);
- ``set_twist(v, omega)`` + ``step(duration_s)``: continuous control with the real robot's limits and
  its 0.5 s command timeout.

The robot camera is the MJCF camera ``World.camera_name`` at the chosen profile's height and field of
view; ``LOOK_UP`` / ``LOOK_DOWN`` tilt it. Ground truth is ``pose()``; what the robot knows is
``odometry()`` (equal to the true pose at ``reset``, drifting afterwards when noise is configured).
"""

import math
from pathlib import Path

import mujoco
import numpy as np

from ovnav.scenes.labels import SceneLabels, label_model
from ovnav.sim import motion, robot
from ovnav.sim.actions import TILT_STEP_DEG, Action
from ovnav.sim.camera import PROFILES, CameraProfile
from ovnav.sim.compose import compose
from ovnav.sim.controller import TwistController, TwistLimits
from ovnav.sim.lidar import Mid360, Mid360Config
from ovnav.sim.motion import ActionResult, MotionConfig
from ovnav.sim.odometry import OdometryNoise, WheelOdometry
from ovnav.sim.sensors import RobotSensors, SensorReadings

_SETTLE_S = 0.2
"""Physics time after ``reset`` for the wheels and caster to settle on the floor."""
_FLOOR_PROBE_M = 0.1
_STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
"""What ``World.get_state`` saves of the physics: everything the integrator reads (time, qpos, qvel,
act, warm start, controls, applied forces, mocap)."""
"""``reset`` puts the wheels on the surface found within this height of z = 0 below the robot's centre."""


def _yaw_quat(yaw_rad: float) -> np.ndarray:
    return np.array([math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)])


def _yaw_of(quat_wxyz: np.ndarray) -> float:
    w, x, y, z = quat_wxyz
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


class _Base:
    """The ``motion.MotionBase`` the action loop drives: the world's controller tick."""

    def __init__(self, world: "World"):
        self._world = world
        self.control_period_s = robot.CONTROL_PERIOD_S

    def odometry_pose(self) -> tuple[float, float, float]:
        return self._world._odometry.pose()

    def odometry_speed(self) -> tuple[float, float]:
        odometry = self._world._odometry
        return odometry.v_mps, odometry.omega_radps

    def drive(self, v_mps: float, omega_radps: float) -> bool:
        world = self._world
        world._twist.command(v_mps, omega_radps, world.data.time)
        return world._tick(stop_when_blocked=True)

    def halt(self) -> None:
        self._world._halt()

    def bumper_pressed(self) -> bool:
        return self._world._sensors.contact_ahead(self._world.data)

    def now_s(self) -> float:
        return float(self._world.data.time)


class World:
    """A scene with the Create 3 in it.

    ``scene_path``: an MJCF scene without the robot (None: the robot's own floor,
    ``robots/create3/scene.xml``). ``camera``: the robot camera's profile. ``seed`` seeds odometry
    noise and the lidar pattern. Raises ``UserError`` for a missing or broken scene file.
    """

    def __init__(
        self,
        scene_path: str | Path | None = None,
        camera: CameraProfile = PROFILES["ovon"],
        seed: int = 0,
        odometry_noise: OdometryNoise | None = None,
        lidar: Mid360Config = Mid360Config(),
        motion_config: MotionConfig = MotionConfig(),
        limits: TwistLimits = TwistLimits(),
    ):
        self.scene_path = None if scene_path is None else Path(scene_path)
        self.camera = camera
        self.spec, self.model = compose(self.scene_path, camera)
        self.data = mujoco.MjData(self.model)
        source = str(robot.SCENE_XML if self.scene_path is None else self.scene_path)
        self.labels: SceneLabels = label_model(self.model, source=source)
        self.camera_name = robot.CAMERA
        self.lidar_site = robot.LIDAR_SITE
        self.motion_config = motion_config
        self._camera_id = self.model.camera(robot.CAMERA).id
        self._camera_level_quat = self.model.cam_quat[self._camera_id].copy()
        self._left_actuator = self.model.actuator(robot.LEFT_WHEEL).id
        self._right_actuator = self.model.actuator(robot.RIGHT_WHEEL).id
        self._root = self.data.joint(robot.ROOT_JOINT)
        self._base_body_id = self.model.body(robot.BASE_BODY).id
        self._substeps = round(robot.CONTROL_PERIOD_S / self.model.opt.timestep)
        self._twist = TwistController(limits)
        self._odometry = WheelOdometry(odometry_noise, seed)
        self._sensors = RobotSensors(self.model)
        self._lidar = Mid360(self.model, robot.LIDAR_SITE, robot.BASE_BODY, lidar, seed)
        self._base = _Base(self)
        self.tilt_deg = camera.pitch_deg
        self.reset(0.0, 0.0, 0.0)

    # -- state -------------------------------------------------------------------------------------

    def reset(self, x_m: float, y_m: float, yaw_rad: float, odometry_seed: int | None = None) -> None:
        """Put the robot at rest at ``(x_m, y_m)`` facing ``yaw_rad``; resets the scene's state,
        the controller, the odometry (to this pose), the camera tilt and the lidar pattern.
        ``odometry_seed``: draw the odometry noise from here on from a generator with this seed (None: go on
        with the current one), so an episode's drift need not depend on the episodes before it."""
        mujoco.mj_resetData(self.model, self.data)
        self._root.qpos[:3] = (x_m, y_m, self._floor_height_m(x_m, y_m))
        self._root.qpos[3:7] = _yaw_quat(yaw_rad)
        self._twist.reset()
        self.set_tilt(self.camera.pitch_deg)
        mujoco.mj_forward(self.model, self.data)
        mujoco.mj_step(self.model, self.data, round(_SETTLE_S / self.model.opt.timestep))
        self.data.time = 0.0
        mujoco.mj_forward(self.model, self.data)
        if odometry_seed is not None:
            self._odometry.reseed(odometry_seed)
        self._odometry.reset(self.pose(), self._sensors.wheel_ticks(self.data))
        self._lidar.reset()

    def get_state(self) -> dict:
        """Everything a later ``set_state`` needs to continue bit for bit: the physics integration
        state (``mj_getState``), the camera tilt, the controller, the odometry and the lidar pattern;
        plain data (numpy arrays, numbers, dicts) so it can go into a training checkpoint."""
        physics = np.empty(mujoco.mj_stateSize(self.model, _STATE_SPEC))
        mujoco.mj_getState(self.model, self.data, physics, _STATE_SPEC)
        return {"physics": physics, "tilt_deg": self.tilt_deg, "twist": self._twist.get_state(),
                "odometry": self._odometry.get_state(), "lidar": self._lidar.get_state()}

    def set_state(self, state: dict) -> None:
        """Continue from a ``get_state`` of a world of the same scene (raises ``ValueError`` otherwise)."""
        physics = np.asarray(state["physics"], dtype=np.float64)
        expected = mujoco.mj_stateSize(self.model, _STATE_SPEC)
        if physics.shape != (expected,):
            raise ValueError(f"world state has {physics.size} physics values, this scene needs {expected}: "
                             "the state comes from another scene or robot model")
        mujoco.mj_setState(self.model, self.data, physics, _STATE_SPEC)
        self.set_tilt(state["tilt_deg"])
        mujoco.mj_forward(self.model, self.data)
        self._twist.set_state(state["twist"])
        self._odometry.set_state(state["odometry"])
        self._lidar.set_state(state["lidar"])

    def _floor_height_m(self, x_m: float, y_m: float) -> float:
        """Height of the floor below ``(x_m, y_m)``: the surface within +-0.1 m of z = 0, else 0."""
        self._root.qpos[:3] = (x_m, y_m, 10.0)  # out of the way of the probe
        mujoco.mj_kinematics(self.model, self.data)
        start = np.array([x_m, y_m, _FLOOR_PROBE_M])
        down = np.array([0.0, 0.0, -1.0])
        distance = mujoco.mj_ray(self.model, self.data, start, down, None, 1, self._base_body_id, None)
        return _FLOOR_PROBE_M - distance if 0 <= distance <= 2 * _FLOOR_PROBE_M else 0.0

    def pose(self) -> tuple[float, float, float]:
        """Ground-truth ``(x_m, y_m, yaw_rad)`` of the robot's base in the scene."""
        qpos = self._root.qpos
        return float(qpos[0]), float(qpos[1]), _yaw_of(qpos[3:7])

    def odometry(self) -> tuple[float, float, float]:
        """The robot's own estimate ``(x_m, y_m, yaw_rad)`` from its wheel encoders."""
        return self._odometry.pose()

    def odometry_twist(self) -> tuple[float, float]:
        """``(v_mps, omega_radps)`` measured by the encoders over the last control tick."""
        return self._odometry.v_mps, self._odometry.omega_radps

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def set_tilt(self, tilt_deg: float) -> float:
        """Pitch the camera (positive looks up), limited to +-``robot.TILT_LIMIT_DEG``; returns it."""
        self.tilt_deg = max(-robot.TILT_LIMIT_DEG, min(robot.TILT_LIMIT_DEG, float(tilt_deg)))
        half = math.radians(self.tilt_deg) / 2
        pitch = np.array([math.cos(half), math.sin(half), 0.0, 0.0])
        mujoco.mju_mulQuat(self.model.cam_quat[self._camera_id], self._camera_level_quat, pitch)
        return self.tilt_deg

    # -- driving -----------------------------------------------------------------------------------

    def _tick(self, stop_when_blocked: bool = False) -> bool:
        """One base-controller period: limits -> wheel velocity targets -> physics -> odometry.

        With ``stop_when_blocked``, contact ahead while driving forward is checked after every physics
        step and triggers the bump reflex (``halt``) at once. Returns whether it was blocked."""
        data = self.data
        period_s = robot.CONTROL_PERIOD_S
        blocked = False
        if stop_when_blocked and max(self._twist.current[0], self._twist.target[0]) > 0:
            blocked = self._sensors.contact_ahead(data)
            if blocked:
                self._halt()
        self._set_wheels(self._twist.update(data.time + period_s, period_s))
        if stop_when_blocked and not blocked and self._twist.current[0] > 0:
            for substep in range(1, self._substeps + 1):
                mujoco.mj_step(self.model, data)
                if self._sensors.contact_ahead(data):
                    blocked = True
                    self._halt()
                    rest_s = (self._substeps - substep) * self.model.opt.timestep
                    self._set_wheels(self._twist.update(data.time + rest_s, rest_s))
                    mujoco.mj_step(self.model, data, self._substeps - substep)
                    break
        else:
            mujoco.mj_step(self.model, data, self._substeps)
        self._odometry.update(self._sensors.wheel_ticks(data), period_s)
        return blocked

    def _set_wheels(self, twist: tuple[float, float]) -> None:
        left, right = robot.wheel_speeds_radps(*twist)
        self.data.ctrl[self._left_actuator] = left
        self.data.ctrl[self._right_actuator] = right

    def _halt(self) -> None:
        self._twist.halt()

    def execute(self, action: Action | int) -> ActionResult:
        """Run one discrete action to completion (closed loop on odometry).

        ``MOVE_FORWARD`` 0.25 m, ``TURN_LEFT`` / ``TURN_RIGHT`` 30 deg; a blocked move ends early with
        ``collided=True``. ``STOP`` halts the base. ``LOOK_UP`` / ``LOOK_DOWN`` tilt the camera 30 deg.
        Afterwards positions and contacts in ``data`` are those of the final state (``mj_forward``), as
        after ``reset`` and ``set_state``: what a render sees, and what makes ``get_state`` exact.
        """
        action = Action(action)
        if action in (Action.LOOK_UP, Action.LOOK_DOWN):
            step = TILT_STEP_DEG if action == Action.LOOK_UP else -TILT_STEP_DEG
            self.set_tilt(self.tilt_deg + step)
            return ActionResult(False, 0.0, 0.0, 0.0)
        result = motion.execute(self._base, action, self.motion_config)
        mujoco.mj_forward(self.model, self.data)
        return result

    def set_twist(self, v_mps: float, omega_radps: float) -> tuple[float, float]:
        """Command a body twist now (as ``/cmd_vel``); returns it after clamping to the limits.
        It holds until the next command or for the timeout (0.5 s), then the base stops."""
        return self._twist.command(v_mps, omega_radps, self.data.time)

    def step(self, duration_s: float) -> bool:
        """Advance ``duration_s`` (whole control periods) executing the last command; returns whether
        the robot touched the scene. Contact ahead while driving forward stops the base (the bump
        reflex); turning and backing away still work."""
        touched = False
        for _ in range(max(1, round(duration_s / robot.CONTROL_PERIOD_S))):
            self._tick(stop_when_blocked=True)
            touched = touched or self._sensors.hull_contact(self.data)
        return touched

    # -- sensing -----------------------------------------------------------------------------------

    def sensors(self) -> SensorReadings:
        """Bumper, cliff, IR, IMU and wheel encoders now."""
        return self._sensors.read(self.data)

    def lidar_points(self) -> np.ndarray:
        """The next MID-360 frame: (N, 4) float32 x, y, z (lidar frame, metres), intensity."""
        return self._lidar.scan(self.data)
