"""An occupancy picture built on the robot from lidar frames and odometry (no scene map needed).

Each frame's points (base_link) are moved into the odom frame with the odometry pose; points in
the robot's height band are obstacles, the rest of each beam's ground track up to its hit is seen
free space (a 2-D ray march per point, vectorised). ``picture`` draws free, obstacle and unknown cells
with the trajectory on top.
"""

import math

import cv2
import numpy as np

OBSTACLE_BAND_M = (0.05, 0.6)
"""Heights (above the floor, base_link z) that block the robot."""
FREE_RGB, OBSTACLE_RGB, UNKNOWN_RGB, PATH_RGB, ROBOT_RGB = (235, 235, 235), (40, 40, 40), (150, 150, 160), \
    (220, 40, 40), (30, 120, 220)


class LidarMap:
    def __init__(self, resolution_m: float = 0.05, size_m: float = 30.0, max_range_m: float = 8.0):
        self.resolution_m = resolution_m
        self.cells = int(round(size_m / resolution_m))
        self.origin_m = -size_m / 2
        self.max_range_m = max_range_m
        self.hits = np.zeros((self.cells, self.cells), np.int32)
        self.seen = np.zeros((self.cells, self.cells), bool)

    def _cell(self, xy: np.ndarray) -> np.ndarray:
        return np.floor((xy - self.origin_m) / self.resolution_m).astype(np.int64)

    def add(self, points_base: np.ndarray, pose_xy_yaw: tuple[float, float, float], max_points: int = 4000) -> None:
        """Integrate one frame: (N, 4) points in base_link, odometry pose (x_m, y_m, yaw_rad)."""
        if len(points_base) == 0:
            return
        if len(points_base) > max_points:
            points_base = points_base[:: int(math.ceil(len(points_base) / max_points))]
        x, y, yaw = pose_xy_yaw
        c, s = math.cos(yaw), math.sin(yaw)
        px, py, pz = points_base[:, 0], points_base[:, 1], points_base[:, 2]
        r = np.hypot(px, py)
        keep = (r > 0.2) & (r < self.max_range_m)
        world = np.stack([x + c * px - s * py, y + s * px + c * py], 1)[keep]
        obstacle = (pz[keep] > OBSTACLE_BAND_M[0]) & (pz[keep] < OBSTACLE_BAND_M[1])
        # free space: sample each beam's ground track from the robot to just before the hit
        fractions = np.linspace(0.0, 0.95, 24)[None, :, None]
        track = np.array([x, y])[None, None, :] + fractions * (world[:, None, :] - np.array([x, y])[None, None, :])
        self._mark(self.seen, self._cell(track.reshape(-1, 2)))
        hit_cells = self._cell(world[obstacle])
        inside = self._inside(hit_cells)
        np.add.at(self.hits, (hit_cells[inside, 1], hit_cells[inside, 0]), 1)
        self._mark(self.seen, hit_cells)

    def _inside(self, cells: np.ndarray) -> np.ndarray:
        return (cells >= 0).all(axis=1) & (cells < self.cells).all(axis=1)

    def _mark(self, grid: np.ndarray, cells: np.ndarray) -> None:
        cells = cells[self._inside(cells)]
        grid[cells[:, 1], cells[:, 0]] = True

    def picture(self, path_xy_yaw: list[tuple[float, float, float]], scale: int = 4,
                margin_m: float = 1.0) -> np.ndarray:
        """(H, W, 3) uint8 RGB, north up (odom +y up), cropped to what was seen plus ``margin_m``."""
        image = np.empty((self.cells, self.cells, 3), np.uint8)
        image[:] = UNKNOWN_RGB
        image[self.seen] = FREE_RGB
        image[self.hits >= 2] = OBSTACLE_RGB
        rows, cols = np.nonzero(self.seen | (self.hits > 0))
        path = np.asarray([p[:2] for p in path_xy_yaw]).reshape(-1, 2)
        if len(path):
            pc = self._cell(path)
            rows, cols = np.concatenate([rows, pc[:, 1]]), np.concatenate([cols, pc[:, 0]])
        if len(rows) == 0:
            rows, cols = np.array([self.cells // 2]), np.array([self.cells // 2])
        pad = int(margin_m / self.resolution_m)
        r0, r1 = max(rows.min() - pad, 0), min(rows.max() + pad + 1, self.cells)
        c0, c1 = max(cols.min() - pad, 0), min(cols.max() + pad + 1, self.cells)
        crop = np.ascontiguousarray(image[r0:r1, c0:c1][::-1].repeat(scale, 0).repeat(scale, 1))

        def to_px(xy):
            cell = (np.asarray(xy) - self.origin_m) / self.resolution_m
            return int((cell[0] - c0) * scale), int((r1 - cell[1]) * scale)

        for a, b in zip(path[:-1], path[1:]):
            cv2.line(crop, to_px(a), to_px(b), PATH_RGB, max(1, scale // 2))
        if len(path_xy_yaw):
            x, y, yaw = path_xy_yaw[-1]
            centre = to_px((x, y))
            cv2.circle(crop, centre, int(0.17 / self.resolution_m * scale), ROBOT_RGB, 2)
            tip = to_px((x + 0.3 * math.cos(yaw), y + 0.3 * math.sin(yaw)))
            cv2.line(crop, centre, tip, ROBOT_RGB, 2)
        return crop
