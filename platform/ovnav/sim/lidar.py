"""A simulated Livox MID-360: 360 deg x -7..52 deg, non-repetitive pattern, one frame per 100 ms.

The real MID-360 sweeps a pattern that never repeats, so the cloud integrated over frames fills the
field of view. Here point ``k`` of the endless sequence points along the ``k``-th element of the R2
low-discrepancy sequence (additive recurrence on the plastic number), mapped to azimuth and to
elevation with uniform density per solid angle; frame ``f`` uses points ``f*N .. f*N+N-1``, so every
frame is spread over the whole field of view and consecutive frames interleave without repeating.
All rays of a frame are cast at one instant with ``mujoco.mj_multiRay``, excluding the robot's base
body (hull, mast and the lidar itself).

Intensity stands in for Livox reflectivity (0-255): the hit geom's colour luminance times the cosine
of the incidence angle.
"""

import math
from dataclasses import dataclass

import mujoco
import numpy as np

_PLASTIC = 1.324717957244746
_R2 = (1.0 / _PLASTIC, 1.0 / _PLASTIC**2)


@dataclass(frozen=True)
class Mid360Config:
    points_per_frame: int = 20_000
    """200k points/s at 10 Hz."""
    frame_period_s: float = 0.1
    min_elevation_deg: float = -7.0
    max_elevation_deg: float = 52.0
    min_range_m: float = 0.1
    max_range_m: float = 40.0
    range_noise_std_m: float = 0.0
    """Gaussian range noise (the real sensor: about 0.02 m)."""


def scan_directions(first_point: int, count: int, config: Mid360Config) -> np.ndarray:
    """(count, 3) unit ray directions in the lidar frame (x forward, y left, z up) of points
    ``first_point .. first_point + count - 1`` of the scan sequence."""
    k = np.arange(first_point, first_point + count, dtype=np.float64) + 0.5
    u = np.mod(k * _R2[0], 1.0)
    w = np.mod(k * _R2[1], 1.0)
    azimuth = 2 * np.pi * u
    lo, hi = math.sin(math.radians(config.min_elevation_deg)), math.sin(math.radians(config.max_elevation_deg))
    sin_el = lo + (hi - lo) * w
    cos_el = np.sqrt(1.0 - sin_el**2)
    return np.stack([cos_el * np.cos(azimuth), cos_el * np.sin(azimuth), sin_el], axis=1)


def _geom_reflectivity(model: mujoco.MjModel) -> np.ndarray:
    """(ngeom,) luminance 0-255 of each geom's colour (its material's, when it has one)."""
    rgba = model.geom_rgba.copy()
    has_material = model.geom_matid >= 0
    rgba[has_material] = model.mat_rgba[model.geom_matid[has_material]]
    return (rgba[:, :3] @ np.array([0.299, 0.587, 0.114])) * 255.0


class Mid360:
    """Casts MID-360 frames from a site of a compiled model."""

    def __init__(
        self, model: mujoco.MjModel, site: str, exclude_body: str, config: Mid360Config = Mid360Config(), seed: int = 0
    ):
        self.model = model
        self.config = config
        self.site_id = model.site(site).id
        self.exclude_body_id = model.body(exclude_body).id
        self._reflectivity = _geom_reflectivity(model)
        self._seed = seed
        n = config.points_per_frame
        self._geom = np.zeros(n, np.int32)
        self._dist = np.zeros(n)
        self._normal = np.zeros(3 * n)
        self.reset()

    def reset(self) -> None:
        """Restart the pattern (the seed picks where in the endless sequence it starts)."""
        self._rng = np.random.default_rng(self._seed)
        self._start_point = int(self._rng.integers(0, 2**31))
        self.frame_index = 0

    def get_state(self) -> dict:
        return {"rng": self._rng.bit_generator.state, "start_point": self._start_point, "frame_index": self.frame_index}

    def set_state(self, state: dict) -> None:
        self._rng.bit_generator.state = state["rng"]
        self._start_point, self.frame_index = int(state["start_point"]), int(state["frame_index"])

    def scan(self, data: mujoco.MjData) -> np.ndarray:
        """The next frame: (N, 4) float32 ``x, y, z`` (metres, lidar frame) and intensity, one row per
        ray that hit within range (N <= ``points_per_frame``)."""
        config = self.config
        n = config.points_per_frame
        local = scan_directions(self._start_point + self.frame_index * n, n, config)
        self.frame_index += 1
        rot = data.site_xmat[self.site_id].reshape(3, 3)
        world = np.ascontiguousarray((local @ rot.T).reshape(-1))
        mujoco.mj_multiRay(
            self.model, data, data.site_xpos[self.site_id], world, None, 1, self.exclude_body_id,
            self._geom, self._dist, self._normal, n, config.max_range_m,
        )
        hit = (self._dist >= config.min_range_m) & (self._dist <= config.max_range_m)
        dist = self._dist[hit]
        if config.range_noise_std_m > 0:
            dist = dist + self._rng.normal(0.0, config.range_noise_std_m, dist.shape)
        directions = local[hit]
        normals = self._normal.reshape(-1, 3)[hit]
        cos_incidence = np.abs(np.einsum("ij,ij->i", normals, (directions @ rot.T)))
        intensity = self._reflectivity[self._geom[hit]] * cos_incidence
        out = np.empty((dist.shape[0], 4), np.float32)
        out[:, :3] = directions * dist[:, None]
        out[:, 3] = intensity
        return out
