"""Goal viewpoints: navigable positions near an object from which the robot's camera sees it.

A cell is a viewpoint of an instance when
1. it is navigable and reachable (in the given component mask),
2. its centre lies within ``max_surface_distance_m`` (about 1 m) of the instance's top-down
   footprint (all heights: a picture on the wall counts by where it hangs), and
3. a ray from the camera position above the cell (``camera_height_m``) to one of the instance's
   sample points hits that instance first (rays stop at any visible geom), with the point inside
   the camera's vertical field of view (the robot can turn, so any heading is allowed).

Sample points are the instance's geom centres and its geom vertices pulled 10 % towards their geom
centre (so rays do not graze edges).
"""

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy import ndimage

from ovnav.scenes import footprint
from ovnav.scenes.labels import ObjectInstance
from ovnav.scenes.occupancy import OccupancyGrid, object_polygons


@dataclass(frozen=True)
class ViewpointConfig:
    max_surface_distance_m: float = 1.0
    camera_height_m: float = 1.31
    vfov_deg: float | None = None
    """Vertical field of view that must contain the sample point; None disables the check."""
    max_sample_points: int = 24


def footprint_mask(model: mujoco.MjModel, data: mujoco.MjData, grid: OccupancyGrid,
                   instance: ObjectInstance) -> np.ndarray:
    """(H, W) bool: cells overlapped by the instance's top-down footprint."""
    mask = np.zeros(grid.shape, bool)
    for polygon in object_polygons(model, data, instance.geom_ids):
        footprint.rasterise(polygon, grid.origin_xy_m, grid.resolution_m, grid.shape, mask)
    return mask


def sample_points(model: mujoco.MjModel, data: mujoco.MjData, instance: ObjectInstance,
                  limit: int, rng: np.random.Generator | None = None) -> np.ndarray:
    """(N, 3) world points on or inside the instance to aim visibility rays at."""
    points = []
    for g in instance.geom_ids:
        centre = data.geom_xpos[g].copy()
        points.append(centre[None])
        verts = footprint.world_vertices(model, data, g)
        if verts is not None and len(verts):
            points.append(centre + 0.9 * (verts - centre))
    every = np.concatenate(points)
    if len(every) > limit:
        rng = rng or np.random.default_rng(0)
        keep = np.concatenate([[0], rng.choice(np.arange(1, len(every)), limit - 1, replace=False)])
        every = every[keep]
    return every


def instance_viewpoints(model: mujoco.MjModel, data: mujoco.MjData, grid: OccupancyGrid,
                        instance: ObjectInstance, reachable: np.ndarray,
                        config: ViewpointConfig = ViewpointConfig()) -> np.ndarray:
    """(N, 2) world x, y of the instance's viewpoints (cell centres); (0, 2) when it has none."""
    mask = footprint_mask(model, data, grid, instance)
    if not mask.any():
        return np.zeros((0, 2))
    distance_m = ndimage.distance_transform_edt(~mask) * grid.resolution_m
    rows, cols = np.nonzero(reachable & (distance_m <= config.max_surface_distance_m))
    if len(rows) == 0:
        return np.zeros((0, 2))
    targets = sample_points(model, data, instance, config.max_sample_points)
    own = np.zeros(model.ngeom, bool)
    own[list(instance.geom_ids)] = True
    geomid = np.zeros(len(targets), np.int32)
    dist = np.zeros(len(targets), np.float64)
    keep = []
    for row, col in zip(rows, cols):
        x, y = grid.cell_to_world(int(row), int(col))
        origin = np.array([x, y, config.camera_height_m])
        vec = targets - origin
        if config.vfov_deg is not None:
            elevation = np.degrees(np.arctan2(vec[:, 2], np.hypot(vec[:, 0], vec[:, 1])))
            if not (np.abs(elevation) <= config.vfov_deg / 2).any():
                continue
        mujoco.mj_multiRay(model, data, origin, vec.ravel(), None, True, -1, geomid, dist, None,
                           len(targets), math.inf)
        hit = (geomid >= 0) & own[np.clip(geomid, 0, None)] & (dist <= 1.0 + 1e-6)
        if config.vfov_deg is not None:
            hit &= np.abs(elevation) <= config.vfov_deg / 2
        if hit.any():
            keep.append((x, y))
    return np.array(keep, np.float64).reshape(-1, 2)
