"""The Create 3 model: every MJCF name, asset path and physical constant the simulator uses.

Names are those of ``robots/create3/create3.xml`` with the prefix ``World`` attaches the robot under
(``ROBOT_PREFIX``), so they never collide with names in a scene. Sources of the numbers are listed
in ``robots/create3/README.md``.
"""

import math

from ovnav.paths import CREATE3_DIR

ROBOT_XML = CREATE3_DIR / "create3.xml"
SCENE_XML = CREATE3_DIR / "scene.xml"
ROBOT_PREFIX = "create3/"

# Geometry and mass (create3_sim URDF and control configuration).
WHEEL_RADIUS_M = 0.03575
WHEEL_SEPARATION_M = 0.233
WHEEL_WIDTH_M = 0.015
WHEEL_MASS_KG = 0.2
BODY_RADIUS_M = 0.17
BODY_MASS_KG = 2.3
CASTER_X_M = 0.125
CASTER_RADIUS_M = 0.01
ENCODER_TICKS_PER_REV = 508.8

# Limits of the real robot's base controller.
MAX_SPEED_MPS = 0.306
MAX_ANGULAR_SPEED_RADPS = 1.9
MAX_ACCEL_MPS2 = 0.9
MAX_ANGULAR_ACCEL_RADPS2 = 7.725
CMD_TIMEOUT_S = 0.5
HALT_DECEL_MPS2 = 5.0
"""Emergency-stop (bump reflex) deceleration; assumed (kept below the tyres' grip so it does not skid)."""
HALT_ANGULAR_DECEL_RADPS2 = HALT_DECEL_MPS2 / (WHEEL_SEPARATION_M / 2)

# Physics settings the controllers are tuned for (World enforces them on every scene).
TIMESTEP_S = 0.005
CONTROL_PERIOD_S = 0.02
"""The rate of the base controller, odometry and the action loop (50 Hz, 4 physics steps)."""

# Mast on the turning axis: the camera is on top, the lidar part way up. Heights above the floor.
MAST_X_M = 0.0
MAST_RADIUS_M = 0.0125
MAST_BOTTOM_M = 0.09
CAMERA_X_M = 0.016
CAMERA_HOUSING_X_M = 0.0
LIDAR_HEIGHT_M = 0.46
TILT_LIMIT_DEG = 60.0
"""LOOK_UP / LOOK_DOWN keep the camera pitch within +- this."""

# Sensors (Create 3 documentation).
IR_FOV_DEG = 10.0
IR_MIN_RANGE_M = 0.025
IR_MAX_RANGE_M = 0.20
CLIFF_DROP_M = 0.03
"""A cliff sensor reports a cliff when the floor below it is this much further than nominal."""
CLIFF_SENSOR_HEIGHT_M = 0.02


def name(local: str) -> str:
    """The compiled-model name of a robot element named ``local`` in create3.xml."""
    return ROBOT_PREFIX + local


BASE_BODY = name("base")
ROOT_JOINT = name("root")
LEFT_WHEEL = name("left_wheel")
"""Joint, geom, body and actuator share this name (one per wheel)."""
RIGHT_WHEEL = name("right_wheel")
CAMERA = name("camera")
CAMERA_HOUSING = name("camera_housing")
MAST = name("mast")
LIDAR_SITE = name("lidar")
LIDAR_HOUSING = name("lidar_housing")
IMU_SITE = name("imu")
CHASSIS = name("chassis")
HULL_GEOMS = (name("chassis"), name("mast"), name("lidar_housing"))
"""Geoms whose contact with the scene is a collision (wheels and caster touch the floor)."""
BUMPER_TRAVEL_M = 0.012
"""Contact gap of the hull geoms: contacts this close are sensed (inactive, no force) before touching."""
BUMP_MAX_NORMAL_Z = 0.7
"""Only contacts with a normal at least 45 deg from vertical push the hull sideways (bump); the
floor or the top of a threshold under the chassis does not."""

BUMPER_ZONES = ("bump_left", "bump_front_left", "bump_front_center", "bump_front_right", "bump_right")
"""Create 3 hazard frame names, left to right."""
BUMPER_ZONE_EDGES_DEG = (90.0, 45.0, 15.0, -15.0, -45.0, -90.0)
"""Bearings (from +x, counter-clockwise) that bound the zones above; contacts outside do not bump."""

CLIFF_SITES = tuple(name(s) for s in ("cliff_front_left", "cliff_front_right", "cliff_side_left", "cliff_side_right"))
IR_SITES = tuple(
    name(s)
    for s in (
        "ir_side_left", "ir_left", "ir_front_left", "ir_front_center",
        "ir_front_right", "ir_right", "ir_side_right",
    )
)
IMU_GYRO = name("imu_gyro")
IMU_ACCEL = name("imu_accel")
IMU_QUAT = name("imu_quat")


def wheel_speeds_radps(v_mps: float, omega_radps: float) -> tuple[float, float]:
    """(left, right) wheel angular speeds that realise the body twist ``(v, omega)``."""
    half = omega_radps * WHEEL_SEPARATION_M / 2
    return (v_mps - half) / WHEEL_RADIUS_M, (v_mps + half) / WHEEL_RADIUS_M


def ticks_from_angle(angle_rad: float) -> int:
    """Encoder count of a wheel turned by ``angle_rad`` from zero (a counter steps at whole ticks)."""
    return math.floor(angle_rad / (2 * math.pi) * ENCODER_TICKS_PER_REV)
