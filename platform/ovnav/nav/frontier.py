"""The paper's privileged frontier explorer (the default ``expert`` teacher).

It keeps a fog-of-war map on the top-down grid: each step, the cells the camera could see (within
``visibility_m`` and the camera's horizontal FOV, rays stopped by obstacles at robot height) become
explored. Frontiers are explored navigable cells next to unexplored free cells. While the goal is far,
it drives to the nearest frontier by geodesic path length (one Dijkstra from the robot over the
navigable grid, which is A* with a zero heuristic towards the set of frontiers) and keeps that target
until it is explored or reached. Once within ``beeline_m`` of the nearest goal viewpoint (geodesic),
it follows the goal's shortest path; at the goal it turns to face the object and STOPs.

Exploration is privileged the way the paper's is: the planner knows the true navigable grid; only
the choice of where to look is limited by what has been seen.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage

from ovnav.nav.geodesic import DistanceField, cells_of_points
from ovnav.nav.teachers import (
    ARRIVED_M,
    FORWARD_TOLERANT_DEG,
    SIGHTED_FRACTION,
    TOLERANT_ARRIVED_M,
    TOLERANT_FORWARD_DEG,
    CollisionMemory,
    PrivilegedState,
    face_or_stop,
    greedy_step,
    move_to_goal,
    nearest_viewpoint_m,
)
from ovnav.sim.actions import Action


@dataclass(frozen=True)
class FrontierConfig:
    visibility_m: float = 3.0
    beeline_m: float = 3.5
    """Switch to the goal's shortest path once the geodesic distance to a viewpoint is below this."""
    target_reached_m: float = 0.5
    min_target_m: float = 0.5
    """Prefer frontiers at least this far (geodesic) so a target is never the cell the robot is on."""
    near_explored_m: float = 0.3
    """The robot's own surroundings count as seen (it cannot stand somewhere without knowing it)."""
    ray_step_deg: float = 1.0
    forward_tolerance_deg: float = 0.0
    """Drive on when the best heading is at most this far from the current one (``greedy_step``)."""
    arrived_m: float = ARRIVED_M
    """Face the object and STOP within this straight distance of a goal viewpoint."""
    stop_view_fraction: float | None = None
    """Near a viewpoint, STOP without turning further once the goal covers this share of the frame
    (``teachers.face_or_stop``); None: only once facing the object."""
    scan_turn: Action | None = None
    """While exploring, turn this way towards a frontier heading more than ``SCAN_NEAR_STEPS`` turn
    steps off (``teachers.greedy_step``'s ``far_turn``); None: the short way."""


def visible_cells(free: np.ndarray, resolution_m: float, cell: tuple[int, int], yaw_rad: float,
                  hfov_deg: float, range_m: float, ray_step_deg: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, cols)`` of the cells seen from ``cell`` facing ``yaw_rad``.

    Rays fan over the FOV; each walks in half-cell steps and stops after its first non-free cell
    (that cell is seen too). Rows grow with world y, columns with world x (the grid convention).
    """
    half = math.radians(hfov_deg) / 2
    angles = yaw_rad + np.radians(np.arange(-math.degrees(half), math.degrees(half) + 1e-9, ray_step_deg))
    steps = np.arange(0.0, range_m / resolution_m, 0.5)
    rows = np.rint(cell[0] + np.outer(np.sin(angles), steps)).astype(int)
    cols = np.rint(cell[1] + np.outer(np.cos(angles), steps)).astype(int)
    h, w = free.shape
    inside = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    rows_c, cols_c = np.clip(rows, 0, h - 1), np.clip(cols, 0, w - 1)
    blocked = ~free[rows_c, cols_c] | ~inside
    # a sample is seen when no earlier sample of its ray was blocked
    earlier_blocked = np.cumsum(blocked, axis=1) - blocked
    seen = (earlier_blocked == 0) & inside
    return rows_c[seen], cols_c[seen]


class FrontierExplorer:
    """Frontier exploration, then the goal's shortest path, face the object, STOP."""

    name = "expert"

    def __init__(self, seed: int = 0, config: FrontierConfig = FrontierConfig()):
        self.seed = seed
        self.config = config
        self.explored: np.ndarray | None = None
        self.target_cell: tuple[int, int] | None = None
        self.target_field: DistanceField | None = None
        self.mode = "explore"
        self.memory = CollisionMemory()

    def reset(self, state: PrivilegedState) -> None:
        self.explored = np.zeros(state.grid.free.shape, bool)
        self.target_cell, self.target_field, self.mode = None, None, "explore"
        self.memory.reset()

    def get_state(self) -> dict:
        """The episode's memory: explored cells, the frontier target and mode, blocked moves."""
        return {"explored": None if self.explored is None else self.explored.copy(),
                "target_cell": None if self.target_cell is None else list(self.target_cell),
                "mode": self.mode, "blocked": self.memory.get_state()}

    def set_state(self, saved: dict, state: PrivilegedState) -> None:
        """Continue from ``get_state``; the target's distance field is recomputed on ``state``'s graph."""
        explored = saved["explored"]
        self.explored = None if explored is None else np.asarray(explored, bool).copy()
        cell = saved["target_cell"]
        self.target_cell = None if cell is None else (int(cell[0]), int(cell[1]))
        self.target_field = None if cell is None else DistanceField(
            state.grid, state.planning_graph.distance_field([self.target_cell]))
        self.mode = str(saved["mode"])
        self.memory.set_state(saved["blocked"])

    def _observe(self, state: PrivilegedState) -> tuple[np.ndarray, np.ndarray]:
        """Mark what the camera sees now as explored; returns those cells' ``(rows, cols)``."""
        grid, c = state.grid, self.config
        x, y, yaw = state.pose
        cell = grid.world_to_cell(x, y)
        rows, cols = visible_cells(grid.free, grid.resolution_m, cell, yaw, state.hfov_deg, c.visibility_m,
                                   c.ray_step_deg)
        self.explored[rows, cols] = True
        k = int(math.ceil(c.near_explored_m / grid.resolution_m))
        h, w = self.explored.shape
        self.explored[max(0, cell[0] - k):min(h, cell[0] + k + 1), max(0, cell[1] - k):min(w, cell[1] + k + 1)] = True
        return rows, cols

    def frontiers(self, state: PrivilegedState) -> np.ndarray:
        """(H, W) bool: explored navigable cells with an unexplored free 4-neighbour."""
        unexplored_free = state.grid.free & ~self.explored
        near_unexplored = ndimage.binary_dilation(unexplored_free, structure=ndimage.generate_binary_structure(2, 1))
        return self.explored & state.grid.navigable & near_unexplored

    def _choose_target(self, state: PrivilegedState, frontier: np.ndarray) -> None:
        grid, c = state.grid, self.config
        start = grid.world_to_cell(*state.pose[:2])
        if not math.isfinite(state.goal_field.cell_value(*start)):
            start = state.goal_field.nearest_reachable_cell(*state.pose[:2]) or start
        dist, _ = state.planning_graph.distances_from(start)
        candidates = np.where(frontier & np.isfinite(dist), dist, np.inf)
        far = np.where(candidates >= c.min_target_m, candidates, np.inf)
        pick = far if np.isfinite(far).any() else candidates
        if not np.isfinite(pick).any():
            self.target_cell, self.target_field = None, None
            return
        self.target_cell = tuple(int(v) for v in np.unravel_index(int(np.argmin(pick)), pick.shape))
        self.target_field = DistanceField(grid, state.planning_graph.distance_field([self.target_cell]))

    def act(self, state: PrivilegedState) -> Action:
        if self.explored is None:
            self.reset(state)
        self.memory.update(state)
        self._observe(state)
        c = self.config
        if nearest_viewpoint_m(state) <= c.arrived_m:
            return face_or_stop(state, c.stop_view_fraction)
        if self.mode == "explore" and self._may_head_for_goal(state):
            self.mode = "goal"
        if self.mode == "explore":
            action = self._explore_step(state)
            if action is not None:
                return action
            self.mode = "goal"  # nothing left to explore: the goal's path
        return move_to_goal(state, self.memory, c.forward_tolerance_deg, c.arrived_m, c.stop_view_fraction)

    def _may_head_for_goal(self, state: PrivilegedState) -> bool:
        """Leave exploration for the goal's path: within ``beeline_m`` (geodesic) of a viewpoint."""
        return state.goal_field.at(*state.pose[:2]) <= self.config.beeline_m

    def _explore_step(self, state: PrivilegedState) -> Action | None:
        frontier = self.frontiers(state)
        stale = self.target_cell is None or not frontier[self.target_cell] or (
            self.target_field.at(*state.pose[:2]) <= self.config.target_reached_m
        )
        for _ in range(2):
            if stale:
                self._choose_target(state, frontier)
                if self.target_cell is None:
                    return None
            masks = (state.planning_graph.navigable, state.grid.navigable)
            action = greedy_step(self.target_field, state.grid, state.pose, masks, self.memory,
                                 self.config.forward_tolerance_deg, self.config.scan_turn)
            if action is not None:
                return action
            frontier[self.target_cell] = False  # reached: take the next frontier
            stale = True
        return None


class TolerantFrontierExplorer(FrontierExplorer):
    """The frontier explorer made easier to imitate: it drives on along headings up to one turn step
    off the best one, and STOPs anywhere within ``TOLERANT_ARRIVED_M`` of a viewpoint (once facing
    the object).

    The plain explorer turns unless its heading is the best of the 12 (within 1 cm of progress), so in
    the states a DAgger student visits nearly every label is a turn whose direction depends on the
    explorer's hidden frontier target; a student that cannot infer the target learns to spin in place.
    With ``TOLERANT_FORWARD_DEG`` (30) three headings of twelve say FORWARD in open space. The plain
    explorer also STOPs only within 0.1 m, so a student inside the 0.25 m success radius is mostly
    told to move on.
    """

    name = "expert-tolerant"

    def __init__(self, seed: int = 0, config: FrontierConfig = FrontierConfig(
            forward_tolerance_deg=TOLERANT_FORWARD_DEG, arrived_m=TOLERANT_ARRIVED_M)):
        super().__init__(seed, config)


class SightedFrontierExplorer(TolerantFrontierExplorer):
    """The tolerant explorer that heads for the goal only once it has been in view: some frame of the
    episode showed it on at least ``SIGHTED_FRACTION`` of its pixels (``PrivilegedState.goal_view_fraction``).

    The frontier explorers leave exploration within ``beeline_m`` (3.5 m geodesic) of a viewpoint,
    seen or not, so they turn towards goals behind walls, a label no student can infer from its
    frames. This one explores until the goal mask shows the goal, and from then on follows its path
    from any distance. It still STOPs only when near a viewpoint and facing the object.
    """

    name = "expert-sighted"

    def __init__(self, seed: int = 0, config: FrontierConfig = FrontierConfig(
            forward_tolerance_deg=TOLERANT_FORWARD_DEG, arrived_m=TOLERANT_ARRIVED_M)):
        super().__init__(seed, config)
        self.sighted = False

    def reset(self, state: PrivilegedState) -> None:
        super().reset(state)
        self.sighted = False

    def get_state(self) -> dict:
        return {**super().get_state(), "sighted": self.sighted}

    def set_state(self, saved: dict, state: PrivilegedState) -> None:
        super().set_state(saved, state)
        self.sighted = bool(saved["sighted"])

    def _may_head_for_goal(self, state: PrivilegedState) -> bool:
        self.sighted = self.sighted or state.goal_view_fraction >= SIGHTED_FRACTION
        return self.sighted


class ForwardSightedExplorer(SightedFrontierExplorer):
    """The sighted explorer that also drives on along headings two turn steps (``FORWARD_TOLERANT_DEG``, 60 deg)
    off the best one, as long as the move still makes progress.

    The shipped student of the sighted one turns in 85 % of its steps (dev_unseen 8-17, ``--audit-teacher``),
    in spins of a full circle and more, and the sighted one's labels for those states are turns in 83 %;
    in its own episodes the teacher turns in about half of its steps. In open space five headings of
    twelve now say FORWARD instead of three (22.7 % FORWARD labels in those student states, against 15.8 %).
    """

    name = "expert-forward"

    def __init__(self, seed: int = 0, config: FrontierConfig = FrontierConfig(
            forward_tolerance_deg=FORWARD_TOLERANT_DEG, arrived_m=TOLERANT_ARRIVED_M)):
        super().__init__(seed, config)


class ViewStopFrontierExplorer(SightedFrontierExplorer):
    """The sighted explorer whose STOP needs the goal in the frame, not the robot facing it: within
    ``TOLERANT_ARRIVED_M`` of a viewpoint it STOPs once the goal covers ``SIGHTED_FRACTION`` of the
    frame, and turns towards the object only while it does not show.

    The sighted one turns until the nearest instance is within 15 deg of straight ahead. A student that
    arrives with the goal in view but off-centre is told to turn, once or twice, and then to STOP, so
    STOP is about 0.3 % of its labels (49 of 18,000 replayed steps in stage 8) and greedy students
    reach the success radius and never STOP. Success needs no facing; this label asks for what the
    student can see, the goal in its mask, where it stands. Tried with a 5x STOP weight (stage 9 of
    the shipped policy's card), it did not make STOP labels more common, and the student STOPped
    short of the radius more often.
    """

    name = "expert-view-stop"

    def __init__(self, seed: int = 0, config: FrontierConfig = FrontierConfig(
            forward_tolerance_deg=TOLERANT_FORWARD_DEG, arrived_m=TOLERANT_ARRIVED_M,
            stop_view_fraction=SIGHTED_FRACTION)):
        super().__init__(seed, config)


class ScanningSightedExplorer(SightedFrontierExplorer):
    """The sighted explorer that, while exploring, turns left whenever its frontier heading is out of
    view (more than ``SCAN_NEAR_STEPS`` turn steps, 30 deg, off), and the short way only towards a
    heading at the edge of the view or nearer.

    The frontier target is hidden from the student: which way the sighted explorer turns to it, the
    short way, is a label the student's frames cannot tell, so a student that guesses wrong spins a
    full circle and more (``ForwardSightedExplorer``). This label is one direction whenever the frame
    cannot show where to go: scan left until the way on comes into view, then head for it. Its paths
    turn more (up to 300 deg instead of 180); the goal's path, once the goal was seen, still turns the
    short way.
    """

    name = "expert-scan"

    def __init__(self, seed: int = 0, config: FrontierConfig = FrontierConfig(
            forward_tolerance_deg=TOLERANT_FORWARD_DEG, arrived_m=TOLERANT_ARRIVED_M,
            scan_turn=Action.TURN_LEFT)):
        super().__init__(seed, config)


class CloseScanningExplorer(ScanningSightedExplorer):
    """The scanning explorer that STOPs only within ``ARRIVED_M`` (0.1 m) of a viewpoint, facing the object.

    With ``TOLERANT_ARRIVED_M`` (0.2 m) its STOP labels fall anywhere from 0 to 0.2 m outside the viewpoint
    region, and its students STOP a little farther: of the shipped stage 17's 17 failures on val_unseen
    10-49, three are STOPs 0.28, 0.30 and 0.35 m from a viewpoint, just outside the 0.25 m success radius.
    Between 0.1 and 0.2 m this one drives on into the region (a 0.25 m step), so the student's STOP
    labels sit deeper inside the radius.
    """

    name = "expert-scan-close"

    def __init__(self, seed: int = 0, config: FrontierConfig = FrontierConfig(
            forward_tolerance_deg=TOLERANT_FORWARD_DEG, arrived_m=ARRIVED_M,
            scan_turn=Action.TURN_LEFT)):
        super().__init__(seed, config)


INNER_MARGIN_M = 0.25
"""``InnerScanningExplorer`` heads for viewpoints at least this far inside the viewpoint region (one forward step)."""


def inner_viewpoints_xy_m(grid, instances_xy_m: Sequence[np.ndarray], margin_m: float) -> np.ndarray:
    """(M, 2) the goal viewpoints whose cell centres lie at least ``margin_m`` from every navigable cell
    that is no viewpoint (of any goal instance): the inside of the viewpoint region.

    ``instances_xy_m``: per instance an (N_i, 2) array of viewpoints (``GoalSet.viewpoints_xy_m``).
    An instance whose viewpoints all lie shallower keeps its deepest ones, so every instance stays a goal.
    """
    cells = [np.array(cells_of_points(grid, xy), int).reshape(-1, 2) for xy in instances_xy_m]
    region = np.zeros(grid.navigable.shape, bool)
    for c in cells:
        region[c[:, 0], c[:, 1]] = True
    outside = grid.navigable & ~region
    if not outside.any():
        return np.concatenate([np.asarray(xy, np.float64).reshape(-1, 2) for xy in instances_xy_m])
    depth_m = ndimage.distance_transform_edt(~outside) * grid.resolution_m
    kept = []
    for xy, c in zip(instances_xy_m, cells):
        if len(c) == 0:
            continue
        depth = depth_m[c[:, 0], c[:, 1]]
        kept.append(np.asarray(xy, np.float64).reshape(-1, 2)[depth >= min(margin_m, float(depth.max()))])
    return np.concatenate(kept)


class InnerScanningExplorer(CloseScanningExplorer):
    """The close scanning explorer whose goal is the inside of the viewpoint region: it plans to, and
    STOPs within ``ARRIVED_M`` of, only the viewpoints ``INNER_MARGIN_M`` or more from the region's edge
    (``inner_viewpoints_xy_m``).

    The other explorers descend the goal field to the nearest viewpoint, which lies on the region's
    edge, so every STOP label is at most 0.1 m inside it and a student that STOPs one step early fails:
    with the close explorer's labels, 5 of stage 26's 21 failures on val_unseen 50-99 are STOPs
    0.30-0.62 m from a viewpoint. This one's STOPs leave a step of slack before the 0.25 m success radius.
    Success is still judged on every viewpoint.
    """

    name = "expert-scan-inner"

    def __init__(self, seed: int = 0, config: FrontierConfig = FrontierConfig(
            forward_tolerance_deg=TOLERANT_FORWARD_DEG, arrived_m=ARRIVED_M,
            scan_turn=Action.TURN_LEFT), margin_m: float = INNER_MARGIN_M):
        super().__init__(seed, config)
        self.margin_m = margin_m
        self._goal_key: str | None = None
        self._goal: dict = {}

    def inner_state(self, state: PrivilegedState) -> PrivilegedState:
        """``state`` with the inner viewpoints and their geodesic and planning fields (computed once per goal set)."""
        goal_set = state.episode.goal_set
        if self._goal_key != goal_set.key:
            xy = inner_viewpoints_xy_m(state.grid, goal_set.viewpoints_xy_m, self.margin_m)
            cells = cells_of_points(state.grid, xy)
            self._goal = {"viewpoints_xy_m": xy,
                          "goal_field": DistanceField(state.grid, state.graph.distance_field(cells)),
                          "planning_field": DistanceField(state.grid, state.planning_graph.distance_field(cells))}
            self._goal_key = goal_set.key
        return replace(state, **self._goal)

    def reset(self, state: PrivilegedState) -> None:
        super().reset(self.inner_state(state))

    def act(self, state: PrivilegedState) -> Action:
        return super().act(self.inner_state(state))

    def set_state(self, saved: dict, state: PrivilegedState) -> None:
        super().set_state(saved, self.inner_state(state))


AHEAD_MIN_M = 1.0
"""``AheadScanningExplorer`` heads for frontier cells in the current view at least this far (straight line)."""
AHEAD_BEARING_COST_M_PER_RAD = 1.0
"""It ranks them by straight distance less this much per radian off the current heading."""


class AheadScanningExplorer(InnerScanningExplorer):
    """The inner scanning explorer that, while exploring, drives on towards open space the frame shows:
    whenever a frontier cell lies in the current view at least ``AHEAD_MIN_M`` away, it targets the one
    farthest along the view (less ``AHEAD_BEARING_COST_M_PER_RAD`` per radian off its heading), and only
    with none in view falls back to the nearest frontier (scanning left towards it).

    The other explorers target the nearest frontier by path length, which often lies behind the robot
    (the edge of what it saw a few steps ago) while the frame shows a corridor or a doorway leading on.
    In the states a student visits in new apartments, their labels turn 76-83 % of the time and say
    FORWARD only at the heading of a target no frame shows, so the student learns to spin (runs of 55
    and more left turns) and does not learn where to drive on. This one's FORWARD labels point where the
    frame is open and unexplored, and it turns when the view ahead holds nothing new.
    """

    name = "expert-scan-ahead"

    def __init__(self, seed: int = 0, config: FrontierConfig = FrontierConfig(
            forward_tolerance_deg=TOLERANT_FORWARD_DEG, arrived_m=ARRIVED_M,
            scan_turn=Action.TURN_LEFT), margin_m: float = INNER_MARGIN_M):
        super().__init__(seed, config, margin_m)
        self.in_view: np.ndarray | None = None
        """(H, W) bool: the cells the camera sees at this step (set by each ``act`` before it plans)."""

    def _observe(self, state: PrivilegedState) -> tuple[np.ndarray, np.ndarray]:
        rows, cols = super()._observe(state)
        self.in_view = np.zeros(state.grid.free.shape, bool)
        self.in_view[rows, cols] = True
        return rows, cols

    def ahead_scores(self, state: PrivilegedState, frontier: np.ndarray) -> np.ndarray:
        """(H, W) float: each in-view frontier cell's rank (straight metres along the view, less the bearing
        cost); -inf for every other cell and for those nearer than ``AHEAD_MIN_M``."""
        grid = state.grid
        x, y, yaw = state.pose
        rows, cols = np.nonzero(frontier & self.in_view)
        scores = np.full(frontier.shape, -np.inf)
        if len(rows) == 0:
            return scores
        r0, c0 = grid.world_to_cell(x, y)
        dy, dx = (rows - r0) * grid.resolution_m, (cols - c0) * grid.resolution_m
        dist_m = np.hypot(dx, dy)
        bearing = np.abs((np.arctan2(dy, dx) - yaw + math.pi) % (2 * math.pi) - math.pi)
        far = dist_m >= AHEAD_MIN_M
        scores[rows[far], cols[far]] = dist_m[far] - AHEAD_BEARING_COST_M_PER_RAD * bearing[far]
        return scores

    def _aim_ahead(self, state: PrivilegedState, frontier: np.ndarray) -> bool:
        """Target the best-ranked in-view frontier cell; False, the target unchanged, when there is none."""
        scores = self.ahead_scores(state, frontier)
        if not np.isfinite(scores).any():
            return False
        self.target_cell = tuple(int(v) for v in np.unravel_index(int(np.argmax(scores)), scores.shape))
        self.target_field = DistanceField(state.grid, state.planning_graph.distance_field([self.target_cell]))
        return True

    def _choose_target(self, state: PrivilegedState, frontier: np.ndarray) -> None:
        if not self._aim_ahead(state, frontier):
            super()._choose_target(state, frontier)

    def _explore_step(self, state: PrivilegedState) -> Action | None:
        if self.target_cell is None or not self.in_view[self.target_cell]:
            self._aim_ahead(state, self.frontiers(state))
        return super()._explore_step(state)
