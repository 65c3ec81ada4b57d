"""The Create 3's own sensors in the simulator: bumper, cliff and IR proximity, IMU, wheel encoders.

Poses come from ``robots/create3/create3.xml`` (documented in its README). The bumper is contact based:
a sideways contact of the chassis with the scene presses the zone whose bearing contains the contact
point. The hull reports inactive contacts (no force) up to ``robot.BUMPER_TRAVEL_M`` = 12 mm away, so
the bumper presses just before the hull touches and the bump reflex stops the robot short of the
obstacle. Cliff and IR sensors cast rays from their sites along the site's z axis; each IR
sensor casts a small cone covering its 10 deg field of view. The IMU and encoders read MuJoCo sensors.
"""

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ovnav.sim import robot


@dataclass(frozen=True)
class SensorReadings:
    time_s: float
    bump: tuple[bool, ...]
    """Per zone of ``robot.BUMPER_ZONES`` (left to right): pressed."""
    cliff: tuple[bool, ...]
    """Per ``robot.CLIFF_SITES`` (front left, front right, side left, side right): floor missing below."""
    cliff_range_m: np.ndarray
    """(4,) float: distance to the floor below each cliff sensor, inf when nothing is in range."""
    ir_range_m: np.ndarray
    """(7,) float: distance to the nearest surface for each ``robot.IR_SITES`` (left to right), inf
    beyond the 0.20 m range, at least the 0.025 m minimum range."""
    gyro_radps: np.ndarray
    """(3,) angular velocity in the IMU frame."""
    accel_mps2: np.ndarray
    """(3,) specific force in the IMU frame (reads +9.81 on z at rest)."""
    orientation_wxyz: np.ndarray
    """(4,) IMU orientation in the world frame."""
    wheel_ticks: tuple[int, int]
    """(left, right) encoder counts (508.8 per wheel revolution)."""
    wheel_speed_radps: tuple[float, float]

    @property
    def bumped_zones(self) -> tuple[str, ...]:
        return tuple(zone for zone, pressed in zip(robot.BUMPER_ZONES, self.bump) if pressed)

    @property
    def ir_detects(self) -> tuple[bool, ...]:
        """Per IR sensor: an obstacle within range."""
        return tuple(bool(r <= robot.IR_MAX_RANGE_M) for r in self.ir_range_m)


_NO_CONTACTS = np.empty(0, int)


def _cone(half_angle_rad: float) -> np.ndarray:
    """(5, 3) unit directions about +z: the axis and four rays at the cone's edge."""
    s, c = math.sin(half_angle_rad), math.cos(half_angle_rad)
    return np.array([[0, 0, 1], [s, 0, c], [-s, 0, c], [0, s, c], [0, -s, c]], float)


class RobotSensors:
    """Reads the robot's sensors from a compiled model that contains the Create 3."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.base_body_id = model.body(robot.BASE_BODY).id
        self.hull_geom_ids = frozenset(model.geom(g).id for g in robot.HULL_GEOMS)
        self.chassis_geom_id = model.geom(robot.CHASSIS).id
        hull = np.zeros(model.ngeom, bool)
        hull[list(self.hull_geom_ids)] = True
        self._hull_mask = hull
        self._cliff_sites = [model.site(s).id for s in robot.CLIFF_SITES]
        self._ir_sites = [model.site(s).id for s in robot.IR_SITES]
        self._ir_cone = _cone(math.radians(robot.IR_FOV_DEG / 2))
        self._wheel_pos = [model.sensor(robot.name(f"{w}_wheel_pos")).adr[0] for w in ("left", "right")]
        self._wheel_vel = [model.sensor(robot.name(f"{w}_wheel_vel")).adr[0] for w in ("left", "right")]
        self._gyro = model.sensor(robot.IMU_GYRO).adr[0]
        self._accel = model.sensor(robot.IMU_ACCEL).adr[0]
        self._quat = model.sensor(robot.IMU_QUAT).adr[0]
        self._ray_geom = np.zeros(5, np.int32)
        self._ray_dist = np.zeros(5)

    def _hull_contacts(self, data: mujoco.MjData) -> np.ndarray:
        """Indices of the contacts that press the hull sideways (within the bumper travel)."""
        contacts = data.contact
        geoms = contacts.geom  # (ncon, 2)
        if self.hull_geom_ids.isdisjoint(geoms.ravel().tolist()):
            return _NO_CONTACTS
        hull = self._hull_mask[geoms].any(axis=1)
        sideways = np.abs(contacts.frame[:, 2]) < robot.BUMP_MAX_NORMAL_Z
        return np.flatnonzero(hull & sideways & (contacts.dist <= robot.BUMPER_TRAVEL_M))

    def hull_contact(self, data: mujoco.MjData) -> bool:
        """Whether a hull geom touches (or is within the bumper travel of) the scene."""
        return self._hull_contacts(data).size > 0

    def contact_ahead(self, data: mujoco.MjData) -> bool:
        """Whether a hull contact lies ahead of its hull geom's centre (it blocks driving forward).

        The chassis's contacts ahead are bumper presses; the mast's (a table edge) block as well."""
        pressing = self._hull_contacts(data)
        if pressing.size == 0:
            return False
        forward = data.xmat[self.base_body_id].reshape(3, 3)[:, 0]
        for i in pressing:
            contact = data.contact[i]
            for geom in contact.geom:
                if self._hull_mask[geom] and float(forward @ (contact.pos - data.geom_xpos[geom])) > 0:
                    return True
        return False

    def bumper(self, data: mujoco.MjData) -> tuple[bool, ...]:
        """Pressed state of each zone of ``robot.BUMPER_ZONES`` (chassis contacts, by bearing)."""
        pressed = [False] * len(robot.BUMPER_ZONES)
        base_pos = data.xpos[self.base_body_id]
        base_rot = data.xmat[self.base_body_id].reshape(3, 3)
        edges = robot.BUMPER_ZONE_EDGES_DEG
        for i in self._hull_contacts(data):
            contact = data.contact[i]
            if self.chassis_geom_id not in (contact.geom[0], contact.geom[1]):
                continue
            local = base_rot.T @ (contact.pos - base_pos)
            bearing_deg = math.degrees(math.atan2(local[1], local[0]))
            for zone in range(len(pressed)):
                if edges[zone] >= bearing_deg > edges[zone + 1]:
                    pressed[zone] = True
        return tuple(pressed)

    def wheel_angles_rad(self, data: mujoco.MjData) -> tuple[float, float]:
        return float(data.sensordata[self._wheel_pos[0]]), float(data.sensordata[self._wheel_pos[1]])

    def wheel_ticks(self, data: mujoco.MjData) -> tuple[int, int]:
        left, right = self.wheel_angles_rad(data)
        return robot.ticks_from_angle(left), robot.ticks_from_angle(right)

    def _cast(self, data: mujoco.MjData, site_id: int, directions_local: np.ndarray) -> float:
        """Nearest hit along ``directions_local`` (site frame), -1 when none."""
        rot = data.site_xmat[site_id].reshape(3, 3)
        directions = (directions_local @ rot.T).reshape(-1)
        mujoco.mj_multiRay(
            self.model, data, data.site_xpos[site_id], directions, None, 1, self.base_body_id,
            self._ray_geom[: len(directions_local)], self._ray_dist[: len(directions_local)], None,
            len(directions_local), mujoco.mjMAXVAL,
        )
        hits = self._ray_dist[: len(directions_local)]
        hits = hits[hits >= 0]
        return float(hits.min()) if hits.size else -1.0

    def cliff_ranges_m(self, data: mujoco.MjData) -> np.ndarray:
        down = np.array([[0.0, 0.0, 1.0]])
        ranges = np.array([self._cast(data, s, down) for s in self._cliff_sites])
        return np.where(ranges < 0, np.inf, ranges)

    def ir_ranges_m(self, data: mujoco.MjData) -> np.ndarray:
        ranges = np.array([self._cast(data, s, self._ir_cone) for s in self._ir_sites])
        ranges = np.where((ranges < 0) | (ranges > robot.IR_MAX_RANGE_M), np.inf, ranges)
        return np.maximum(ranges, robot.IR_MIN_RANGE_M)

    def read(self, data: mujoco.MjData) -> SensorReadings:
        """All sensors at the current state (``data`` after ``mj_step`` or ``mj_forward``)."""
        cliff_range = self.cliff_ranges_m(data)
        cliff = tuple(bool(r > robot.CLIFF_SENSOR_HEIGHT_M + robot.CLIFF_DROP_M) for r in cliff_range)
        sd = data.sensordata
        return SensorReadings(
            time_s=float(data.time),
            bump=self.bumper(data),
            cliff=cliff,
            cliff_range_m=cliff_range,
            ir_range_m=self.ir_ranges_m(data),
            gyro_radps=sd[self._gyro : self._gyro + 3].copy(),
            accel_mps2=sd[self._accel : self._accel + 3].copy(),
            orientation_wxyz=sd[self._quat : self._quat + 4].copy(),
            wheel_ticks=self.wheel_ticks(data),
            wheel_speed_radps=(float(sd[self._wheel_vel[0]]), float(sd[self._wheel_vel[1]])),
        )
