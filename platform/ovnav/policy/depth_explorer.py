"""Frontier exploration on the depth image and odometry: the search of a navigator that has not seen its goal yet
(``PolicyConfig.explore_until_seen``; not in the paper).

The trained policy finds the goal in few of the episodes where it must search far: over 24 held-out apartments a
third of its episodes never show the goal, while it turns on the spot for most of its 500 steps. ``DepthExplorer``
instead drives to the nearest unexplored place, the way the paper's privileged expert does, but on what the robot
itself perceives: a map in the odometry frame built from the depth image, so it runs on the simulator and on the
robot alike.

Map: a ``CELL_M`` grid of ``GRID_CELLS`` x ``GRID_CELLS`` cells centred on the episode's first pose (rows grow with
odometry y, columns with x), each unknown, free or blocked. A pixel (row v, column u) of an H x W frame with
horizontal field of view ``hfov_deg`` (square pixels, f = (W / 2) / tan(hfov / 2)) and depth z along the optical
axis of a level camera ``camera_height_m`` above the floor lies z ahead, (u + 0.5 - W / 2) z / f to the right and
camera_height_m - (v + 0.5 - H / 2) z / f above the floor. Points between ``FLOOR_M`` and ``OBSTACLE_TOP_M`` high
and within ``RANGE_M`` block their cell; each image column is a ray whose cells up to its nearest obstacle (or the
farthest point it sees, at most ``RANGE_M``) become free. Blocked cells stay blocked, except under the robot, whose
own disc is free; a blocked forward move (``bumped``) blocks the cells ahead and is not tried again from there.

Plan: free cells not next to a blocked one are drivable, and paths over cells nearer than ``CLEARANCE_M`` to a
blocked one cost more (``ovnav.nav.geodesic.clearance_cost``); a frontier is a drivable cell with an unknown
4-neighbour, in a connected group of at least ``MIN_FRONTIER_CELLS``. The target is the frontier cell
nearest by path length (at least ``MIN_TARGET_M`` away), kept until it stops being a frontier or is reached. Of
the twelve headings (30 deg turns) whose forward move stays on drivable cells, the one whose move ends nearest the
target by path length wins (a turn counts ``TURN_COST_M``): forward when it is the current heading, else a turn
the short way towards it. With no frontier left, ``action`` returns None and the navigator's network acts.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ovnav.errors import UserError
from ovnav.nav.geodesic import GridGraph, clearance_cost
from ovnav.nav.teachers import CollisionMemory
from ovnav.sim.actions import FORWARD_STEP_M, TURN_STEP_DEG, Action

CELL_M = 0.1
"""Map resolution (metres)."""
GRID_CELLS = 300
"""Map side in cells (30 m: any apartment, from wherever the episode starts)."""
RANGE_M = 4.0
"""Depth beyond this is not mapped."""
FLOOR_M = 0.05
"""Points at most this high are floor."""
OBSTACLE_TOP_M = 1.6
"""Points higher than this (ceiling, hanging lamps) do not block: the robot and its camera mast pass under them."""
ROBOT_RADIUS_M = 0.2
"""The robot's own disc, always free (the Create 3 body is 0.17 m)."""
CLEARANCE_M = 0.3
"""Paths keep this far from blocked cells where they can: nearer cells cost up to 3 times more (``clearance_cost``);
cells next to a blocked one are not drivable."""
MIN_FRONTIER_CELLS = 3
"""Smaller frontier groups (gaps between chair legs, map noise) are not targets."""
MIN_TARGET_M = 0.5
"""A target at least this far by path, so it is never the cell the robot stands on."""
TARGET_REACHED_M = 0.3
MOVE_CHECK_M = (FORWARD_STEP_M / 2, FORWARD_STEP_M)
"""A heading is open when the cells this far along it are drivable."""
TURN_COST_M = 0.05
"""Path length one turn is worth when choosing a heading: ties go to fewer turns."""
APPROACH_M = 0.8
"""``approach`` heads for the drivable cells this close to where the goal was seen (viewpoints lie within about 1 m
of the object)."""

UNKNOWN, FREE, BLOCKED = 0, 1, 2


class DepthExplorer:
    """One episode's depth map in the odometry frame and its frontier target."""

    def __init__(self, hfov_deg: float, camera_height_m: float):
        if not 0.0 < hfov_deg < 180.0:
            raise UserError(f"depth explorer: horizontal field of view {hfov_deg} deg must lie in (0, 180)")
        if not 0.1 <= camera_height_m <= 2.5:
            raise UserError(f"depth explorer: camera height {camera_height_m} m must lie in 0.1-2.5 m")
        self.tan_half_hfov = math.tan(math.radians(hfov_deg) / 2)
        self.camera_height_m = float(camera_height_m)
        self.grid = np.zeros((GRID_CELLS, GRID_CELLS), np.uint8)
        """(GRID_CELLS, GRID_CELLS) UNKNOWN / FREE / BLOCKED."""
        self.origin_m: tuple[float, float] | None = None
        """Odometry (x, y) of the grid's centre: the episode's first pose."""
        self.target: tuple[int, int] | None = None
        self.bumps = CollisionMemory()
        """Poses whose forward move was blocked: not tried again from there with that heading."""

    def reset(self) -> None:
        """Forget the map (a new episode)."""
        self.grid[:] = UNKNOWN
        self.origin_m, self.target = None, None
        self.bumps.reset()

    def cell(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The (row, col) of an odometry position (may lie outside the grid)."""
        ox, oy = self.origin_m
        return (int(math.floor((y_m - oy) / CELL_M)) + GRID_CELLS // 2,
                int(math.floor((x_m - ox) / CELL_M)) + GRID_CELLS // 2)

    def observe(self, depth_m: np.ndarray, x_m: float, y_m: float, yaw_rad: float, bumped: bool = False) -> None:
        """Map one frame: depth_m (H, W) metres along the optical axis (NaN, inf or <= 0: none) seen from the pose
        (x_m, y_m, yaw_rad); ``bumped``: the previous forward move was blocked."""
        depth = np.asarray(depth_m, np.float64)
        if depth.ndim != 2:
            raise UserError(f"the depth explorer needs one (H, W) depth image, got shape {depth.shape}")
        if self.origin_m is None:
            self.origin_m = (x_m, y_m)
        h, w = depth.shape
        valid = np.isfinite(depth) & (depth > 0)
        z = np.where(valid, depth, 0.0)
        focal = (w / 2) / self.tan_half_hfov
        offset = np.arange(w) + 0.5 - w / 2
        right = offset[None, :] * z / focal
        height = self.camera_height_m - (np.arange(h) + 0.5 - h / 2)[:, None] * z / focal
        horizontal = np.hypot(z, right)
        obstacle = valid & (height > FLOOR_M) & (height < OBSTACLE_TOP_M) & (horizontal <= RANGE_M)
        cos, sin = math.cos(yaw_rad), math.sin(yaw_rad)
        seen_m = np.where(valid, horizontal, 0.0).max(axis=0)
        hit_m = np.where(obstacle, horizontal, np.inf).min(axis=0)
        free_m = np.minimum(np.minimum(hit_m - CELL_M, seen_m), RANGE_M)
        bearing = -np.arctan2(offset, focal)
        steps = np.arange(0.0, RANGE_M, CELL_M / 2)
        along = steps[None, :] <= free_m[:, None]
        ray_x = x_m + np.cos(yaw_rad + bearing)[:, None] * steps[None, :]
        ray_y = y_m + np.sin(yaw_rad + bearing)[:, None] * steps[None, :]
        self._mark(ray_x[along], ray_y[along], FREE)
        fwd, rgt = z[obstacle], right[obstacle]
        self._mark(x_m + fwd * cos + rgt * sin, y_m + fwd * sin - rgt * cos, BLOCKED)
        if bumped:
            ahead_m = np.array([FORWARD_STEP_M, FORWARD_STEP_M + CELL_M / 2])[:, None]
            spread = yaw_rad + np.radians([-30.0, -15.0, 0.0, 15.0, 30.0])[None, :]
            self._mark((x_m + ahead_m * np.cos(spread)).ravel(), (y_m + ahead_m * np.sin(spread)).ravel(), BLOCKED)
            self.bumps.blocked.append((x_m, y_m, yaw_rad))
        self._free_disc(x_m, y_m)

    def _mark(self, x_m: np.ndarray, y_m: np.ndarray, value: int) -> None:
        """Set the cells of the points (N,) x, y to ``value``; FREE never overwrites BLOCKED."""
        ox, oy = self.origin_m
        rows = np.floor((y_m - oy) / CELL_M).astype(np.int64) + GRID_CELLS // 2
        cols = np.floor((x_m - ox) / CELL_M).astype(np.int64) + GRID_CELLS // 2
        inside = (rows >= 0) & (rows < GRID_CELLS) & (cols >= 0) & (cols < GRID_CELLS)
        rows, cols = rows[inside], cols[inside]
        if value == FREE:
            keep = self.grid[rows, cols] == UNKNOWN
            rows, cols = rows[keep], cols[keep]
        self.grid[rows, cols] = value

    def _free_disc(self, x_m: float, y_m: float) -> None:
        """Free the cells whose centres lie within ``ROBOT_RADIUS_M`` of (x_m, y_m), and the robot's own cell."""
        ox, oy = self.origin_m
        row, col = self.cell(x_m, y_m)
        k = int(math.ceil(ROBOT_RADIUS_M / CELL_M)) + 1
        rr, cc = np.mgrid[max(0, row - k):min(GRID_CELLS, row + k + 1), max(0, col - k):min(GRID_CELLS, col + k + 1)]
        centre_x = ox + (cc - GRID_CELLS // 2 + 0.5) * CELL_M
        centre_y = oy + (rr - GRID_CELLS // 2 + 0.5) * CELL_M
        disc = np.hypot(centre_x - x_m, centre_y - y_m) <= ROBOT_RADIUS_M
        self.grid[rr[disc], cc[disc]] = FREE
        if 0 <= row < GRID_CELLS and 0 <= col < GRID_CELLS:
            self.grid[row, col] = FREE

    def action(self, x_m: float, y_m: float, yaw_rad: float) -> int | None:
        """The next move towards the frontier target from the pose, or None when no frontier is reachable (or the
        robot has left the map, ``GRID_CELLS`` cells square about the first pose)."""
        area = self._plan_area(x_m, y_m)
        if area is None:
            return None
        four = ndimage.generate_binary_structure(2, 1)
        frontier = area.drivable & ndimage.binary_dilation(area.window == UNKNOWN, structure=four)
        groups, n = ndimage.label(frontier, structure=np.ones((3, 3), bool))
        if n:
            sizes = np.bincount(groups.ravel())
            frontier &= sizes[groups] >= MIN_FRONTIER_CELLS
        distance_m = area.graph.distance_field([area.here])
        r0, c0 = area.corner
        target = None if self.target is None else (self.target[0] - r0, self.target[1] - c0)
        keep = (target is not None and 0 <= target[0] < frontier.shape[0] and 0 <= target[1] < frontier.shape[1]
                and frontier[target] and np.isfinite(distance_m[target]) and distance_m[target] > TARGET_REACHED_M)
        if not keep:
            candidates = np.where(frontier & (distance_m >= MIN_TARGET_M), distance_m, np.inf)
            if not np.isfinite(candidates.min()):
                self.target = None
                return None
            target = tuple(int(v) for v in np.unravel_index(np.argmin(candidates), candidates.shape))
            self.target = (target[0] + r0, target[1] + c0)
        move = self._move_down(area, area.graph.distance_field([target]), x_m, y_m, yaw_rad)
        if move is None:
            self.target = None
        return move

    def approach(self, goal_xy_m: np.ndarray, x_m: float, y_m: float, yaw_rad: float) -> int | None:
        """The next move towards the drivable cells within ``APPROACH_M`` of any of the points (N, 2) x, y (where the
        goal was seen, ``GoalMemory.points_m``), or None when none is reachable or the robot is already there."""
        area = self._plan_area(x_m, y_m)
        if area is None or not len(goal_xy_m):
            return None
        r0, c0 = area.corner
        ox, oy = self.origin_m
        rows = np.floor((goal_xy_m[:, 1] - oy) / CELL_M).astype(np.int64) + GRID_CELLS // 2 - r0
        cols = np.floor((goal_xy_m[:, 0] - ox) / CELL_M).astype(np.int64) + GRID_CELLS // 2 - c0
        inside = (rows >= 0) & (rows < area.window.shape[0]) & (cols >= 0) & (cols < area.window.shape[1])
        goal = np.zeros(area.window.shape, bool)
        goal[rows[inside], cols[inside]] = True
        if not goal.any():
            return None
        near = (ndimage.distance_transform_edt(~goal) * CELL_M <= APPROACH_M) & area.drivable
        targets = list(zip(*np.nonzero(near)))
        if not targets:
            return None
        return self._move_down(area, area.graph.distance_field(targets), x_m, y_m, yaw_rad)

    def _plan_area(self, x_m: float, y_m: float) -> "_PlanArea | None":
        """The known part of the map around the robot, with its drivable cells and their graph; None before the first
        frame or off the map."""
        if self.origin_m is None:
            return None
        row, col = self.cell(x_m, y_m)
        if not (0 <= row < GRID_CELLS and 0 <= col < GRID_CELLS):
            return None
        known = np.nonzero(self.grid != UNKNOWN)
        r0, c0 = max(0, known[0].min() - 2), max(0, known[1].min() - 2)
        r1, c1 = min(GRID_CELLS, known[0].max() + 3), min(GRID_CELLS, known[1].max() + 3)
        window = self.grid[r0:r1, c0:c1]
        open_cells = window != BLOCKED
        drivable = (window == FREE) & (ndimage.distance_transform_edt(open_cells) * CELL_M > CELL_M)
        here = (row - r0, col - c0)
        drivable[here] = True
        graph = GridGraph(drivable, CELL_M, clearance_cost(open_cells, CELL_M, CELL_M, CLEARANCE_M))
        return _PlanArea((r0, c0), window, drivable, here, graph)

    def _move_down(self, area: "_PlanArea", field_m: np.ndarray, x_m: float, y_m: float, yaw_rad: float) -> int | None:
        """Of the twelve headings whose forward move stays on drivable cells (and was not blocked from here), the one
        whose move ends lowest on ``field_m`` (path metres, a turn costing ``TURN_COST_M``): forward when it is the
        current heading, else a turn the short way towards it; None when no move goes down."""
        r0, c0 = area.corner
        best_value, best_turns, best_end_m = math.inf, None, math.inf
        for turns in (0, 1, -1, 2, -2, 3, -3, 4, -4, 5, -5, 6):
            heading = yaw_rad + math.radians(turns * TURN_STEP_DEG)
            if self.bumps.is_blocked(x_m, y_m, heading):
                continue
            ends = [self.cell(x_m + d * math.cos(heading), y_m + d * math.sin(heading)) for d in MOVE_CHECK_M]
            ends = [(r - r0, c - c0) for r, c in ends]
            if not all(0 <= r < area.drivable.shape[0] and 0 <= c < area.drivable.shape[1] and area.drivable[r, c]
                       for r, c in ends):
                continue
            end_m = float(field_m[ends[-1]])
            if end_m + TURN_COST_M * abs(turns) < best_value:
                best_value, best_turns, best_end_m = end_m + TURN_COST_M * abs(turns), turns, end_m
        if best_turns is None or not best_end_m < float(field_m[area.here]):
            return None
        if best_turns == 0:
            return int(Action.MOVE_FORWARD)
        return int(Action.TURN_LEFT if best_turns > 0 else Action.TURN_RIGHT)


@dataclass(frozen=True)
class _PlanArea:
    corner: tuple[int, int]
    """(row, col) of the window's first cell in the map."""
    window: np.ndarray
    """(h, w) uint8 view of the map's known part, with a 2-cell margin."""
    drivable: np.ndarray
    """(h, w) bool: free cells not next to a blocked one, and the robot's own."""
    here: tuple[int, int]
    """The robot's cell in the window."""
    graph: GridGraph
