"""Geodesic distance on the navigable cells of an occupancy grid.

The grid is an 8-connected graph: orthogonal steps cost one cell (``resolution_m``), diagonal steps
``sqrt(2)`` cells and are allowed only when both orthogonal neighbours are navigable (no corner
cutting). ``GridGraph`` is built once per scene; ``GridGraph.distance_field(sources)`` runs one
multi-source Dijkstra (scipy) and returns a ``DistanceField`` whose lookups are O(1), so an episode
computes its goal field once and reads it at every step.

Cells are ``(row, col)`` indices into the grid's ``(H, W)`` arrays; world positions go through the
grid's ``world_to_cell`` / ``cell_to_world``.
"""

import math
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

SQRT2 = math.sqrt(2.0)
# (d_row, d_col, cost in cells); the diagonals need both orthogonal neighbours free.
_STEPS = ((0, 1, 1.0), (1, 0, 1.0), (1, 1, SQRT2), (1, -1, SQRT2))
NEIGHBOURS_8 = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


def _shifted(mask: np.ndarray, d_row: int, d_col: int) -> np.ndarray:
    """``out[r, c] = mask[r + d_row, c + d_col]`` (False outside)."""
    out = np.zeros_like(mask)
    h, w = mask.shape
    out[max(0, -d_row):h - max(0, d_row), max(0, -d_col):w - max(0, d_col)] = mask[
        max(0, d_row):h - max(0, -d_row), max(0, d_col):w - max(0, -d_col)
    ]
    return out


class GridGraph:
    """The navigable cells of an ``(H, W)`` bool mask as a sparse undirected graph.

    ``cell_cost`` (H, W) >= 1 optionally scales each edge by the mean cost of its two cells (a
    planner's preference for clearance); without it distances are plain geodesic metres.
    """

    def __init__(self, navigable: np.ndarray, resolution_m: float, cell_cost: np.ndarray | None = None):
        self.navigable = np.asarray(navigable, bool)
        self.resolution_m = float(resolution_m)
        h, w = self.navigable.shape
        self.node_of = np.full((h, w), -1, np.int64)
        rows, cols = np.nonzero(self.navigable)
        self.node_of[rows, cols] = np.arange(len(rows))
        self.cells = np.stack([rows, cols], axis=1)
        src, dst, cost = [], [], []
        for d_row, d_col, step_cost in _STEPS:
            ok = self.navigable & _shifted(self.navigable, d_row, d_col)
            if d_row and d_col:
                ok &= _shifted(self.navigable, d_row, 0) & _shifted(self.navigable, 0, d_col)
            r, c = np.nonzero(ok)
            src.append(self.node_of[r, c])
            dst.append(self.node_of[r + d_row, c + d_col])
            scale = 1.0 if cell_cost is None else 0.5 * (cell_cost[r, c] + cell_cost[r + d_row, c + d_col])
            cost.append(np.full(len(r), step_cost * self.resolution_m) * scale)
        n = len(rows)
        self.matrix = csr_matrix(
            (np.concatenate(cost), (np.concatenate(src), np.concatenate(dst))), shape=(n, n)
        )

    def _nodes(self, cells: Iterable[tuple[int, int]]) -> np.ndarray:
        nodes = [int(self.node_of[r, c]) for r, c in cells if self._inside(r, c)]
        return np.unique(np.array([n for n in nodes if n >= 0], np.int64))

    def _inside(self, row: int, col: int) -> bool:
        h, w = self.navigable.shape
        return 0 <= row < h and 0 <= col < w

    def distance_field(self, source_cells: Iterable[tuple[int, int]], limit_m: float = np.inf) -> np.ndarray:
        """(H, W) float32 metres from the nearest source cell; ``inf`` where unreachable or blocked.

        Non-navigable source cells are ignored; with none left every value is ``inf``.
        """
        out = np.full(self.navigable.shape, np.inf, np.float32)
        nodes = self._nodes(source_cells)
        if len(nodes) == 0:
            return out
        dist = dijkstra(self.matrix, directed=False, indices=nodes, min_only=True, limit=limit_m)
        out[self.cells[:, 0], self.cells[:, 1]] = dist
        return out

    def distances_from(self, cell: tuple[int, int], limit_m: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
        """Single-source Dijkstra: ``(distance (H, W) float32, predecessor (H, W) int64 node or -1)``."""
        dist_out = np.full(self.navigable.shape, np.inf, np.float32)
        pred_out = np.full(self.navigable.shape, -1, np.int64)
        nodes = self._nodes([cell])
        if len(nodes) == 0:
            return dist_out, pred_out
        dist, pred = dijkstra(
            self.matrix, directed=False, indices=int(nodes[0]), return_predecessors=True, limit=limit_m
        )
        dist_out[self.cells[:, 0], self.cells[:, 1]] = dist
        pred_out[self.cells[:, 0], self.cells[:, 1]] = np.where(pred < 0, -1, pred)
        return dist_out, pred_out

    def path_to(self, predecessor: np.ndarray, goal_cell: tuple[int, int]) -> list[tuple[int, int]]:
        """Cells from the source of ``distances_from`` to ``goal_cell`` (inclusive) via predecessors."""
        node = int(self.node_of[goal_cell])
        if node < 0:
            return []
        path = [tuple(int(v) for v in self.cells[node])]
        while True:
            row, col = path[-1]
            prev = int(predecessor[row, col])
            if prev < 0:
                break
            path.append(tuple(int(v) for v in self.cells[prev]))
        return path[::-1]


def clearance_cost(free: np.ndarray, resolution_m: float, robot_radius_m: float,
                   comfortable_m: float = 0.25, max_extra: float = 2.0) -> np.ndarray:
    """(H, W) float cell costs for a planner that keeps off obstacles: 1 where the cell centre is at
    least ``comfortable_m`` from the nearest blocked cell, rising linearly to ``1 + max_extra`` at
    ``robot_radius_m``."""
    from scipy import ndimage

    clearance_m = ndimage.distance_transform_edt(free) * resolution_m
    closeness = np.clip((comfortable_m - clearance_m) / (comfortable_m - robot_radius_m), 0.0, 1.0)
    return 1.0 + max_extra * closeness


def descend(values_m: np.ndarray, cell: tuple[int, int], max_cells: int = 100_000) -> list[tuple[int, int]]:
    """Steepest descent on a distance field from ``cell`` to a source (value 0): the shortest path.

    Each step moves to the 8-neighbour that minimises ``value + step length`` consistently with the
    graph's costs; returns the cells visited, ``cell`` first. Empty when ``cell`` is unreachable.
    """
    h, w = values_m.shape
    row, col = cell
    if not (0 <= row < h and 0 <= col < w) or not np.isfinite(values_m[row, col]):
        return []
    path = [(row, col)]
    for _ in range(max_cells):
        here = values_m[row, col]
        if here <= 0.0:
            break
        best, best_cell = here, None
        for d_row, d_col in NEIGHBOURS_8:
            r, c = row + d_row, col + d_col
            if 0 <= r < h and 0 <= c < w and values_m[r, c] < best:
                if d_row and d_col and not (
                    np.isfinite(values_m[row + d_row, col]) and np.isfinite(values_m[row, col + d_col])
                ):
                    continue
                best, best_cell = values_m[r, c], (r, c)
        if best_cell is None:
            break
        row, col = best_cell
        path.append(best_cell)
    return path


@dataclass
class DistanceField:
    """Geodesic metres to a goal set over a grid, with O(1) world-position lookups."""

    grid: Any
    """The ``OccupancyGrid`` (``world_to_cell``, ``cell_to_world``, ``resolution_m``)."""
    values_m: np.ndarray
    """(H, W) float32; 0 at the sources, ``inf`` where unreachable or not navigable."""
    search_cells: int = 4
    """How far (in cells) ``at`` looks for a reachable cell when the position's own cell is blocked."""

    def cell_value(self, row: int, col: int) -> float:
        h, w = self.values_m.shape
        return float(self.values_m[row, col]) if 0 <= row < h and 0 <= col < w else math.inf

    def at(self, x_m: float, y_m: float) -> float:
        """Geodesic distance of a world position: its cell's value; for a position whose cell is not
        navigable (a robot touching a wall) the nearest reachable cell within ``search_cells`` plus the
        straight distance to it; ``inf`` when none."""
        row, col = self.grid.world_to_cell(x_m, y_m)
        value = self.cell_value(row, col)
        if math.isfinite(value):
            return value
        best = math.inf
        k = self.search_cells
        h, w = self.values_m.shape
        window = self.values_m[max(0, row - k):min(h, row + k + 1), max(0, col - k):min(w, col + k + 1)]
        for r, c in zip(*np.nonzero(np.isfinite(window))):
            rr, cc = r + max(0, row - k), c + max(0, col - k)
            cx, cy = self.grid.cell_to_world(int(rr), int(cc))
            best = min(best, float(self.values_m[rr, cc]) + math.hypot(cx - x_m, cy - y_m))
        return best

    def path_from(self, x_m: float, y_m: float) -> list[tuple[float, float]]:
        """World waypoints of the shortest path from a position to the nearest source (may be empty)."""
        cell = self.grid.world_to_cell(x_m, y_m)
        if not math.isfinite(self.cell_value(*cell)):
            cell = self.nearest_reachable_cell(x_m, y_m)
            if cell is None:
                return []
        return [self.grid.cell_to_world(r, c) for r, c in descend(self.values_m, cell)]

    def nearest_reachable_cell(self, x_m: float, y_m: float) -> tuple[int, int] | None:
        """The reachable cell within ``search_cells`` closest to a position, or None."""
        row, col = self.grid.world_to_cell(x_m, y_m)
        best, best_cell = math.inf, None
        for d_row in range(-self.search_cells, self.search_cells + 1):
            for d_col in range(-self.search_cells, self.search_cells + 1):
                r, c = row + d_row, col + d_col
                if math.isfinite(self.cell_value(r, c)) and d_row * d_row + d_col * d_col < best:
                    best, best_cell = d_row * d_row + d_col * d_col, (r, c)
        return best_cell


def cells_of_points(grid: Any, xy_m: np.ndarray) -> list[tuple[int, int]]:
    """The grid cells of (N, 2) world positions."""
    return [tuple(int(v) for v in grid.world_to_cell(float(x), float(y))) for x, y in np.asarray(xy_m).reshape(-1, 2)]


def line_of_sight(navigable: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    """True when every cell on the straight segment between cells ``a`` and ``b`` is navigable."""
    n = int(max(abs(b[0] - a[0]), abs(b[1] - a[1])) * 2) + 1
    rows = np.rint(np.linspace(a[0], b[0], n + 1)).astype(int)
    cols = np.rint(np.linspace(a[1], b[1], n + 1)).astype(int)
    h, w = navigable.shape
    if rows.min() < 0 or cols.min() < 0 or rows.max() >= h or cols.max() >= w:
        return False
    return bool(navigable[rows, cols].all())
