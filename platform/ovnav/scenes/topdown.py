"""A top-down picture of an occupancy grid with the labelled objects, the robot and a path.

Shading: navigable cells white, free but too close to an obstacle for the robot light grey,
obstacles dark grey; each object filled with its category colour (``category_colour``) and tagged
with its category name; the robot an oriented disc (its radius, a line for its heading); the path a
polyline. The picture has world +y up and +x right; pixel ``(u, v)`` of a grid cell ``(row, col)``
with ``scale`` pixels per cell is ``u = col*scale .. (col+1)*scale - 1``, ``v = (H - 1 - row)*scale ..``.
"""

import colorsys

import cv2
import mujoco
import numpy as np

from ovnav.scenes.occupancy import OccupancyGrid, object_cells, object_polygons
from ovnav.scenes.vocabulary import category_id

NAVIGABLE_RGB = (255, 255, 255)
FREE_RGB = (200, 200, 200)
OBSTACLE_RGB = (70, 70, 70)
ROBOT_RGB = (220, 30, 30)
PATH_RGB = (30, 90, 230)


def category_colour(category_id: int) -> tuple[int, int, int]:
    """A stable, well spread RGB colour for a 1-based category id."""
    hue = (category_id * 0.618033988749895) % 1.0
    r, g, b = colorsys.hsv_to_rgb(hue, 0.75, 0.9)
    return int(r * 255), int(g * 255), int(b * 255)


def world_to_pixel(grid: OccupancyGrid, x_m: float, y_m: float, scale: int) -> tuple[float, float]:
    """Pixel (u, v) of a world point in the picture drawn at ``scale`` pixels per cell."""
    u = (x_m - grid.origin_xy_m[0]) / grid.resolution_m * scale
    v = (grid.shape[0] - (y_m - grid.origin_xy_m[1]) / grid.resolution_m) * scale
    return u, v


def draw_topdown(grid: OccupancyGrid, model: mujoco.MjModel, labels, robot_xy_yaw=None, path_xy=None,
                 scale: int = 4, data: mujoco.MjData | None = None) -> np.ndarray:
    """(H*scale, W*scale, 3) uint8 RGB picture.

    ``labels``: the ``SceneLabels`` of ``model`` (or None for no objects); ``robot_xy_yaw``: (x_m, y_m,
    yaw_rad) or None; ``path_xy``: (N, 2) world metres or None; ``data``: object poses (default qpos0).
    """
    if data is None:
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
    cells = np.empty(grid.shape + (3,), np.uint8)
    cells[:] = OBSTACLE_RGB
    cells[grid.free] = FREE_RGB
    cells[grid.navigable] = NAVIGABLE_RGB
    tags = []
    def drawing_order(instance) -> tuple[bool, float]:
        geoms = list(instance.geom_ids)
        collides = bool(np.any((model.geom_contype[geoms] != 0) | (model.geom_conaffinity[geoms] != 0)))
        bottom = float(np.min(data.geom_xpos[geoms][:, 2] - model.geom_rbound[geoms]))
        return collides, bottom

    for instance in sorted(labels.instances if labels is not None else (), key=drawing_order):
        polygons = object_polygons(model, data, instance.geom_ids)
        mask = object_cells(grid, polygons)
        if not mask.any():
            continue
        colour = category_colour(category_id(instance.category))
        cells[mask] = colour
        rows, cols = np.nonzero(mask)
        tags.append((instance.category.name, float(cols.mean()), float(rows.mean()), colour))
    picture = np.ascontiguousarray(np.repeat(np.repeat(cells[::-1], scale, axis=0), scale, axis=1))
    height = grid.shape[0]
    if path_xy is not None and len(path_xy) >= 2:
        points = np.array([world_to_pixel(grid, x, y, scale) for x, y in np.asarray(path_xy)[:, :2]])
        cv2.polylines(picture, [np.round(points).astype(np.int32)], False, PATH_RGB,
                      max(1, scale // 2), cv2.LINE_AA)
    font_scale = 0.25 + 0.06 * scale
    for name, col, row, colour in tags:
        u, v = int((col + 0.5) * scale), int((height - 0.5 - row) * scale)
        dark = tuple(int(c * 0.35) for c in colour)
        origin = (u - 3 * len(name) * scale // 4, v)
        for du, dv in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            cv2.putText(picture, name, (origin[0] + du, origin[1] + dv), cv2.FONT_HERSHEY_SIMPLEX, font_scale,
                        (255, 255, 255), 1, cv2.LINE_AA)
        cv2.putText(picture, name, origin, cv2.FONT_HERSHEY_SIMPLEX, font_scale, dark, 1, cv2.LINE_AA)
    if robot_xy_yaw is not None:
        x, y, yaw = robot_xy_yaw
        u, v = world_to_pixel(grid, x, y, scale)
        radius_px = max(2, int(round(grid.robot_radius_m / grid.resolution_m * scale)))
        centre = (int(round(u)), int(round(v)))
        cv2.circle(picture, centre, radius_px, ROBOT_RGB, -1, cv2.LINE_AA)
        tip = (int(round(u + 1.6 * radius_px * np.cos(yaw))), int(round(v - 1.6 * radius_px * np.sin(yaw))))
        cv2.line(picture, centre, tip, (0, 0, 0), max(1, scale // 2), cv2.LINE_AA)
    return picture
