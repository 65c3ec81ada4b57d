"""Exact top-down footprints of MuJoCo geoms inside a height band, and their rasterisation.

Every geom the grid cares about is convex for collision (boxes, spheres, capsules, cylinders,
ellipsoids; meshes collide as their convex hull), so the part of a geom between two heights is a
convex solid and its top-down shadow a convex polygon. ``band_polygon`` computes that polygon from
the geom's vertices: boxes and meshes exactly, round primitives as circumscribed polytopes (at most
``1/cos(pi/24) - 1`` = 0.9 % larger than the true shape, so never smaller). ``rasterise`` marks
every grid cell that the polygon overlaps (separating-axis test of the convex polygon against the
cell square; cells that only touch the polygon's boundary are not marked).

Coordinates: world metres; a grid cell ``(row, col)`` covers ``x in [ox + col*res, ox + (col+1)*res)``
and ``y in [oy + row*res, oy + (row+1)*res)``.
"""

import mujoco
import numpy as np

_SEGMENTS = 24
"""Polygon sides used for round primitives."""
_CIRCUMSCRIBE = 1.0 / np.cos(np.pi / _SEGMENTS)
_EPS_M = 1e-9
_MAX_VERTICES = 64
"""Meshes with more vertices are reduced to their 3-D convex hull first."""

UNSUPPORTED_TYPES = (mujoco.mjtGeom.mjGEOM_PLANE, mujoco.mjtGeom.mjGEOM_HFIELD, mujoco.mjtGeom.mjGEOM_SDF)
"""Geom types without a bounded convex shape; the grid treats planes as floor and skips the rest."""


def _ring(radius: float, z: float) -> np.ndarray:
    angles = np.arange(_SEGMENTS) * (2 * np.pi / _SEGMENTS)
    r = radius * _CIRCUMSCRIBE
    return np.stack([r * np.cos(angles), r * np.sin(angles), np.full(_SEGMENTS, z)], axis=1)


def _unit_ball() -> np.ndarray:
    """Vertices of a polytope that contains the unit sphere, (N, 3)."""
    rings = [np.array([[0.0, 0.0, -_CIRCUMSCRIBE], [0.0, 0.0, _CIRCUMSCRIBE]])]
    for lat in np.linspace(-np.pi / 2, np.pi / 2, 9)[1:-1]:
        rings.append(_ring(np.cos(lat) * _CIRCUMSCRIBE, np.sin(lat) * _CIRCUMSCRIBE))
    return np.concatenate(rings)


_UNIT_BALL = _unit_ball()


def local_vertices(model: mujoco.MjModel, geom_id: int) -> np.ndarray | None:
    """Vertices (N, 3) in the geom frame of a convex solid containing the geom, or None for a plane,
    height field or SDF."""
    kind = int(model.geom_type[geom_id])
    size = model.geom_size[geom_id]
    if kind in UNSUPPORTED_TYPES:
        return None
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
        return signs * size
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return _UNIT_BALL * size[0]
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return _UNIT_BALL * size
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return np.concatenate([_ring(size[0], -size[1]), _ring(size[0], size[1])])
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        cap = _UNIT_BALL * size[0]
        return np.concatenate([cap + [0, 0, size[1]], cap - [0, 0, size[1]]])
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh_id = int(model.geom_dataid[geom_id])
        start, count = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
        vertices = np.asarray(model.mesh_vert[start:start + count], float)
        if count > _MAX_VERTICES:
            vertices = _hull_vertices_3d(vertices)
        return vertices
    return None


def _hull_vertices_3d(points: np.ndarray) -> np.ndarray:
    from scipy.spatial import ConvexHull, QhullError

    try:
        return points[ConvexHull(points).vertices]
    except QhullError:
        return points


def world_vertices(model: mujoco.MjModel, data: mujoco.MjData, geom_id: int) -> np.ndarray | None:
    """``local_vertices`` placed at the geom's pose in ``data`` (after kinematics), (N, 3) metres."""
    local = local_vertices(model, geom_id)
    if local is None:
        return None
    rotation = data.geom_xmat[geom_id].reshape(3, 3)
    return local @ rotation.T + data.geom_xpos[geom_id]


def band_points(vertices: np.ndarray, z_min_m: float, z_max_m: float) -> np.ndarray:
    """xy points (M, 2) whose convex hull is the top-down shadow of the part of conv(vertices)
    with ``z_min_m <= z <= z_max_m``; empty when the solid misses the band.

    Every segment between two vertices lies inside the convex solid, and the solid's edges are
    among these segments, so vertices inside the band plus all segment crossings of the two band
    planes span exactly the clipped solid.
    """
    z = vertices[:, 2]
    inside = vertices[(z >= z_min_m) & (z <= z_max_m), :2]
    parts = [inside]
    i, j = np.triu_indices(len(vertices), k=1)
    for plane_z in (z_min_m, z_max_m):
        zi, zj = z[i] - plane_z, z[j] - plane_z
        crossing = zi * zj < 0
        if np.any(crossing):
            a, b = vertices[i[crossing]], vertices[j[crossing]]
            t = (zi[crossing] / (zi[crossing] - zj[crossing]))[:, None]
            parts.append((a + t * (b - a))[:, :2])
    return np.concatenate(parts) if len(parts) > 1 else inside


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (K, 2) of ``points``; K is 1 or 2 for degenerate input (a point,
    a segment), 0 for none."""
    from scipy.spatial import ConvexHull, QhullError

    if len(points) == 0:
        return points.reshape(0, 2)
    if len(points) >= 3:
        try:
            return points[ConvexHull(points).vertices]
        except QhullError:
            pass
    unique = np.unique(np.round(points, 12), axis=0)
    return unique if len(unique) <= 2 else _monotone_chain(unique)


def _monotone_chain(unique: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull of sorted unique points; collinear input gives its two end points."""

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[np.ndarray] = []
    for p in unique:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[np.ndarray] = []
    for p in unique[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def band_polygon(model: mujoco.MjModel, data: mujoco.MjData, geom_id: int,
                 z_min_m: float, z_max_m: float) -> np.ndarray | None:
    """Counter-clockwise convex polygon (K, 2) of the geom's shadow within the height band, or None
    when the geom misses the band or has no bounded shape."""
    vertices = world_vertices(model, data, geom_id)
    if vertices is None:
        return None
    points = band_points(vertices, z_min_m, z_max_m)
    if len(points) == 0:
        return None
    return convex_hull_2d(points)


def rasterise(polygon: np.ndarray, origin_xy_m: np.ndarray, resolution_m: float,
              shape: tuple[int, int], out: np.ndarray) -> None:
    """Set ``out[row, col] = True`` (``out`` is (H, W) bool) for every cell whose square overlaps
    the interior of the convex ``polygon`` (K, 2), by the separating-axis theorem."""
    half = resolution_m / 2
    lo = (polygon.min(axis=0) - origin_xy_m) / resolution_m
    hi = (polygon.max(axis=0) - origin_xy_m) / resolution_m
    col0, row0 = max(int(np.floor(lo[0])) - 1, 0), max(int(np.floor(lo[1])) - 1, 0)
    col1, row1 = min(int(np.ceil(hi[0])) + 1, shape[1]), min(int(np.ceil(hi[1])) + 1, shape[0])
    if col0 >= col1 or row0 >= row1:
        return
    cx = origin_xy_m[0] + (np.arange(col0, col1) + 0.5) * resolution_m
    cy = origin_xy_m[1] + (np.arange(row0, row1) + 0.5) * resolution_m
    x, y = np.meshgrid(cx, cy)
    hit = ((x + half > polygon[:, 0].min() + _EPS_M) & (x - half < polygon[:, 0].max() - _EPS_M)
           & (y + half > polygon[:, 1].min() + _EPS_M) & (y - half < polygon[:, 1].max() - _EPS_M))
    count = len(polygon)
    if count >= 2:
        for k in range(count if count > 2 else 1):
            a, b = polygon[k], polygon[(k + 1) % count]
            edge = b - a
            normal = np.array([edge[1], -edge[0]]) / np.hypot(edge[0], edge[1])
            reach = (abs(normal[0]) + abs(normal[1])) * half
            offset = (x - a[0]) * normal[0] + (y - a[1]) * normal[1]
            if count == 2:
                hit &= np.abs(offset) < reach - _EPS_M
            else:
                hit &= offset < reach - _EPS_M
    out[row0:row1, col0:col1] |= hit
