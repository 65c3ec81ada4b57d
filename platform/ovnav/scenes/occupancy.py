"""The top-down occupancy grid of a scene at robot height, inflated by the robot radius.

Grid convention (used by the geodesic distances of the navigation task, so it is exact):

* ``origin_xy_m`` is the world (x, y) of the outer corner of cell ``(0, 0)``; rows grow with world
  y, columns with world x: cell ``(row, col)`` covers ``x in [ox + col*res, ox + (col+1)*res)``,
  ``y in [oy + row*res, oy + (row+1)*res)``; ``cell_to_world`` gives its centre. Arrays are
  indexed ``[row, col]``, so an array printed as an image has world +y pointing DOWN (``draw_topdown``
  flips it so that +y points up).
* ``free[row, col]``: the cell has floor under it and no collidable geom overlaps its square between
  ``min_height_m`` (0.02 m, so rugs and thresholds do not block) and ``robot_height_m`` (1.41 m:
  a table top blocks, a door lintel at 2 m does not). Footprints are exact for boxes and meshes
  (convex hulls, as MuJoCo collides them) and at most 0.9 % too large for round primitives.
* ``navigable[row, col]``: a disc of ``robot_radius_m`` centred on the cell centre overlaps no
  blocked cell square, so the robot centred there touches nothing. Cells outside the grid count as
  blocked.

Planes count as floor everywhere; height fields and SDF geoms are ignored.
"""

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy import ndimage

from ovnav.scenes import footprint

MIN_HEIGHT_M = 0.02
SUPPORT_DEPTH_M = 0.05
"""A cell has floor when a geom reaches into ``[-SUPPORT_DEPTH_M, MIN_HEIGHT_M]`` (or a plane exists)."""
PAD_CELLS = 2


@dataclass(frozen=True)
class OccupancyGrid:
    """Free and navigable cells of a scene (see the module docstring for the convention)."""

    origin_xy_m: np.ndarray
    """(2,) world x, y of the outer corner of cell (0, 0), metres."""
    resolution_m: float
    """Cell edge length, metres."""
    free: np.ndarray
    """(H, W) bool: no obstacle between the minimum height and the robot height."""
    navigable: np.ndarray
    """(H, W) bool: the robot disc centred on the cell touches no blocked cell."""
    robot_radius_m: float = 0.17
    robot_height_m: float = 1.41

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) = (rows along y, columns along x)."""
        return self.free.shape

    def world_to_cell(self, x_m: float, y_m: float) -> tuple[int, int]:
        """(row, col) of the cell containing world point (x_m, y_m); may lie outside the grid."""
        col = int(np.floor((x_m - self.origin_xy_m[0]) / self.resolution_m))
        row = int(np.floor((y_m - self.origin_xy_m[1]) / self.resolution_m))
        return row, col

    def cell_to_world(self, row: int, col: int) -> tuple[float, float]:
        """World (x_m, y_m) of the centre of cell (row, col)."""
        return (float(self.origin_xy_m[0] + (col + 0.5) * self.resolution_m),
                float(self.origin_xy_m[1] + (row + 0.5) * self.resolution_m))

    def in_bounds(self, row: int, col: int) -> bool:
        """Whether (row, col) is a cell of the grid."""
        return 0 <= row < self.free.shape[0] and 0 <= col < self.free.shape[1]

    def is_navigable(self, x_m: float, y_m: float) -> bool:
        """Whether the cell containing (x_m, y_m) is navigable (False outside the grid)."""
        row, col = self.world_to_cell(x_m, y_m)
        return self.in_bounds(row, col) and bool(self.navigable[row, col])

    def largest_component(self) -> np.ndarray:
        """(H, W) bool: the largest 8-connected component of ``navigable`` (all False if none)."""
        labels, count = ndimage.label(self.navigable, structure=np.ones((3, 3), bool))
        if count == 0:
            return np.zeros_like(self.navigable)
        sizes = np.bincount(labels.ravel())[1:]
        return labels == (1 + int(np.argmax(sizes)))

    def save(self, path: str | Path) -> None:
        """Write the grid to ``path`` (.npz)."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez_compressed(tmp, origin_xy_m=self.origin_xy_m, resolution_m=self.resolution_m,
                            free=self.free, navigable=self.navigable,
                            robot_radius_m=self.robot_radius_m, robot_height_m=self.robot_height_m)
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path) -> "OccupancyGrid":
        """Read a grid written by ``save``."""
        with np.load(path) as f:
            return cls(np.asarray(f["origin_xy_m"], float), float(f["resolution_m"]),
                       np.asarray(f["free"], bool), np.asarray(f["navigable"], bool),
                       float(f["robot_radius_m"]), float(f["robot_height_m"]))


def obstacle_geoms(model: mujoco.MjModel, exclude_geoms=None) -> list[int]:
    """Geom ids that can block the robot: collidable (contype or conaffinity set), bounded, not excluded."""
    excluded = set(int(g) for g in (exclude_geoms if exclude_geoms is not None else ()))
    collidable = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    return [g for g in range(model.ngeom)
            if collidable[g] and g not in excluded
            and int(model.geom_type[g]) not in footprint.UNSUPPORTED_TYPES]


def _has_floor_plane(model: mujoco.MjModel, data: mujoco.MjData, excluded: set[int]) -> bool:
    for g in range(model.ngeom):
        if g in excluded or int(model.geom_type[g]) != mujoco.mjtGeom.mjGEOM_PLANE:
            continue
        normal_z = data.geom_xmat[g].reshape(3, 3)[2, 2]
        if normal_z > 0.99 and -SUPPORT_DEPTH_M <= data.geom_xpos[g][2] <= MIN_HEIGHT_M:
            return True
    return False


def robot_kernel(robot_radius_m: float, resolution_m: float) -> np.ndarray:
    """(2k+1, 2k+1) bool: cell offsets whose square lies closer than the radius to a cell centre."""
    reach = int(np.ceil(robot_radius_m / resolution_m + 0.5))
    offsets = np.arange(-reach, reach + 1)
    gap = np.maximum(np.abs(offsets) - 0.5, 0.0) * resolution_m
    return np.hypot(gap[None, :], gap[:, None]) < robot_radius_m


def occupancy_grid(model: mujoco.MjModel, resolution_m: float = 0.05, robot_radius_m: float = 0.17,
                   robot_height_m: float = 1.41, exclude_geoms=None,
                   data: mujoco.MjData | None = None) -> OccupancyGrid:
    """The occupancy grid of ``model`` at the poses of ``data`` (default: a fresh MjData at qpos0).

    ``exclude_geoms`` (ids) are ignored, e.g. the robot's own geoms. The grid spans every obstacle
    geom plus ``PAD_CELLS`` cells, with its origin on a multiple of ``resolution_m``.
    """
    if data is None:
        data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    excluded = set(int(g) for g in (exclude_geoms if exclude_geoms is not None else ()))
    geoms = obstacle_geoms(model, excluded)
    vertices = {g: footprint.world_vertices(model, data, g) for g in geoms}
    if not vertices:
        raise ValueError("the model has no bounded collidable geom to build an occupancy grid from")
    every = np.concatenate(list(vertices.values()))
    lo = np.floor(every[:, :2].min(axis=0) / resolution_m) - PAD_CELLS
    hi = np.ceil(every[:, :2].max(axis=0) / resolution_m) + PAD_CELLS
    origin = lo * resolution_m
    shape = (int(hi[1] - lo[1]), int(hi[0] - lo[0]))

    blocked = np.zeros(shape, bool)
    support = np.full(shape, _has_floor_plane(model, data, excluded))
    for g, verts in vertices.items():
        points = footprint.band_points(verts, MIN_HEIGHT_M, robot_height_m)
        if len(points):
            footprint.rasterise(footprint.convex_hull_2d(points), origin, resolution_m, shape, blocked)
        if not support.all():
            points = footprint.band_points(verts, -SUPPORT_DEPTH_M, MIN_HEIGHT_M)
            if len(points):
                footprint.rasterise(footprint.convex_hull_2d(points), origin, resolution_m, shape, support)
    free = support & ~blocked
    kernel = robot_kernel(robot_radius_m, resolution_m)
    reach = kernel.shape[0] // 2
    padded = np.pad(~free, reach, constant_values=True)
    near = ndimage.binary_dilation(padded, structure=kernel)[reach:-reach, reach:-reach]
    return OccupancyGrid(origin, float(resolution_m), free, ~near, float(robot_radius_m), float(robot_height_m))


def object_polygons(model: mujoco.MjModel, data: mujoco.MjData, geom_ids,
                    z_min_m: float = -np.inf, z_max_m: float = np.inf) -> list[np.ndarray]:
    """Top-down convex polygons (K, 2) of the given geoms within a height band (all heights by
    default), for drawing and for measuring how far an object is from navigable cells."""
    polygons = []
    for g in geom_ids:
        if int(model.geom_type[g]) in footprint.UNSUPPORTED_TYPES:
            continue
        verts = footprint.world_vertices(model, data, int(g))
        points = footprint.band_points(verts, max(z_min_m, -1e6), min(z_max_m, 1e6))
        if len(points):
            polygons.append(footprint.convex_hull_2d(points))
    return polygons


def object_cells(grid: OccupancyGrid, polygons: list[np.ndarray]) -> np.ndarray:
    """(H, W) bool: cells overlapped by any of ``polygons``."""
    out = np.zeros(grid.shape, bool)
    for polygon in polygons:
        footprint.rasterise(polygon, grid.origin_xy_m, grid.resolution_m, grid.shape, out)
    return out


def distance_to_cells_m(grid: OccupancyGrid, target: np.ndarray) -> np.ndarray:
    """(H, W) float: straight-line distance (metres) from each cell centre to the nearest cell of
    ``target`` (H, W) bool; inf when ``target`` is empty."""
    if not target.any():
        return np.full(grid.shape, np.inf)
    return ndimage.distance_transform_edt(~target) * grid.resolution_m


def object_reach_m(grid: OccupancyGrid, model: mujoco.MjModel, labels, target: np.ndarray | None = None,
                   data: mujoco.MjData | None = None) -> dict[str, float]:
    """Object name -> distance (metres, cell centre to cell centre) from the object's footprint cells to
    the nearest cell of ``target`` (default: the largest navigable component); inf when unreachable.

    A robot whose centre stands on that cell is this far from the object (to within one cell).
    """
    if data is None:
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
    target = grid.largest_component() if target is None else target
    distance = distance_to_cells_m(grid, target)
    reach = {}
    for instance in labels.instances:
        cells = object_cells(grid, object_polygons(model, data, instance.geom_ids))
        reach[instance.name] = float(distance[cells].min()) if cells.any() else float("inf")
    return reach


def draw_topdown(grid, model, labels, robot_xy_yaw=None, path_xy=None, scale: int = 4, data=None):
    """The top-down picture (H*scale, W*scale, 3) uint8 with +y up; see ``ovnav.scenes.topdown``."""
    from ovnav.scenes.topdown import draw_topdown as draw

    return draw(grid, model, labels, robot_xy_yaw=robot_xy_yaw, path_xy=path_xy, scale=scale, data=data)
