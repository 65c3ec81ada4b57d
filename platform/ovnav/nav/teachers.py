"""Teachers: discrete-action experts that see privileged state (true pose, the grid, the episode).

``TEACHERS`` maps a name to a class: ``expert`` (the paper's frontier explorer,
``ovnav.nav.frontier``), ``expert-tolerant`` (the same, driving on along headings up to 30 deg off the
best one and STOPping anywhere 0.2 m from a viewpoint, for DAgger labels a student can follow),
``expert-sighted`` (the tolerant one, heading for the goal only once it has been in view),
``expert-view-stop`` (the sighted one, STOPping near a viewpoint whenever the goal shows in the frame),
``expert-forward`` (the sighted one, driving on up to 60 deg off), ``expert-scan`` (the sighted one,
turning always left while exploring towards a heading out of view), ``expert-scan-close`` (the scanning
one, STOPping only within 0.1 m of a viewpoint), ``expert-scan-inner`` (the close one, heading for
viewpoints a forward step inside the viewpoint region), ``expert-scan-ahead`` (the inner one, driving on
towards frontier cells in view before turning to the nearest),
``shortest-path`` (follows the goal's geodesic field) and ``random``.
Every teacher provides ``reset(state)`` at episode start and ``act(state) -> Action`` each step;
``build_teacher(name, seed)`` makes one. The environment hands out the state with
``ObjectNavEnv.privileged_state()``.

Both planners move greedily on a distance field of the clearance-weighted grid (paths keep off
walls where there is room, so the physical robot does not scrape them): of the 12 headings reachable by 30 deg
turns, they pick the one whose 0.25 m forward move (through navigable cells only) ends lowest on the
field, keep the current heading when it is nearly as good (no dithering), and turn the short way
towards the chosen heading. Turns add no path length, so paths stay close to the geodesic.
"""

import importlib
import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ovnav.errors import UserError
from ovnav.nav.episodes import Episode
from ovnav.nav.geodesic import DistanceField, GridGraph
from ovnav.nav.metrics import SUCCESS_RADIUS_M
from ovnav.sim.actions import FORWARD_STEP_M, TURN_STEP_DEG, Action

ARRIVED_M = 0.1
"""Teachers consider a goal reached within this straight distance of a viewpoint (success: 0.25 m)."""
FACING_TOLERANCE_DEG = TURN_STEP_DEG / 2
HEADING_KEEP_M = 0.01
"""Keep the current heading when its move ends at most this much higher than the best heading's."""
TOLERANT_FORWARD_DEG = float(TURN_STEP_DEG)
"""The ``expert-tolerant`` teacher's forward tolerance: one turn step off the best heading still drives on."""
FORWARD_TOLERANT_DEG = 2.0 * TURN_STEP_DEG
"""The ``expert-forward`` teacher's forward tolerance: two turn steps off the best heading still drive on."""
SCAN_NEAR_STEPS = 1
"""The ``expert-scan`` teacher turns the short way only towards headings this many turn steps away or
fewer (30 deg: at the edge of the 42 deg benchmark view); farther ones, out of view, it turns left to."""
SURE_SUCCESS_M = SUCCESS_RADIUS_M - 0.05
"""A STOP this close to a viewpoint succeeds with 5 cm to spare."""
TOLERANT_ARRIVED_M = SURE_SUCCESS_M
"""The ``expert-tolerant`` teacher faces the object and STOPs this close to a viewpoint, so its STOP
labels are not confined to a 0.1 m disc."""
SIGHTED_FRACTION = 1e-3
"""The ``expert-sighted`` teacher has seen the goal once this share of a frame shows it (14 pixels of
a 90 x 160 frame, 230 of 360 x 640)."""


@dataclass
class PrivilegedState:
    """What a teacher may look at; shared by reference, do not modify."""

    pose: tuple[float, float, float]
    """Ground-truth (x_m, y_m, yaw_rad)."""
    grid: Any
    """The scene's ``OccupancyGrid``."""
    graph: GridGraph
    goal_field: DistanceField
    """Geodesic metres to the nearest viewpoint (what the reward and metrics use)."""
    planning_graph: GridGraph
    """Roomy navigable cells with clearance costs (``geodesic.clearance_cost``): planned paths keep
    off walls and out of passages too narrow for 30 deg headings."""
    planning_field: DistanceField
    """The goal field on ``planning_graph``."""
    episode: Episode
    viewpoints_xy_m: np.ndarray
    """(N, 2) every goal viewpoint."""
    instance_xy_m: np.ndarray
    """(K, 2) centres of the goal instances (what to face at the end)."""
    hfov_deg: float
    step: int
    last_collided: bool = False
    """The step that led here was a blocked forward move."""
    goal_view_fraction: float = 0.0
    """Share of the current frame's pixels that show the goal category (the GT goal mask the policy
    gets), 0 where no frame is known."""


class Teacher(Protocol):
    """``get_state``/``set_state`` carry the teacher's episode memory as plain data (for exact
    training resumes); ``set_state`` gets the privileged state to rebuild what derives from it."""

    name: str

    def reset(self, state: PrivilegedState) -> None: ...

    def act(self, state: PrivilegedState) -> Action: ...

    def get_state(self) -> dict: ...

    def set_state(self, saved: dict, state: PrivilegedState) -> None: ...


def wrap_rad(angle: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def forward_is_clear(mask: np.ndarray, grid: Any, x_m: float, y_m: float, yaw_rad: float,
                     distance_m: float = FORWARD_STEP_M, skip_m: float = 0.1) -> bool:
    """True when the straight move of ``distance_m`` stays on ``mask`` cells (H, W bool) past its first
    ``skip_m`` (a robot that starts next to an obstacle may still drive away from it)."""
    h, w = mask.shape
    for t in np.arange(skip_m, distance_m + 1e-9, grid.resolution_m / 2):
        row, col = grid.world_to_cell(x_m + t * math.cos(yaw_rad), y_m + t * math.sin(yaw_rad))
        if not (0 <= row < h and 0 <= col < w and mask[row, col]):
            return False
    return True


def turn_towards(yaw_rad: float, target_yaw_rad: float) -> Action:
    """The turn that reaches ``target_yaw_rad`` the short way (left is counter-clockwise)."""
    return Action.TURN_LEFT if wrap_rad(target_yaw_rad - yaw_rad) > 0 else Action.TURN_RIGHT


class CollisionMemory:
    """Forward moves that were blocked in this episode, so a teacher does not repeat them."""

    def __init__(self, radius_m: float = 0.1, tolerance_deg: float = TURN_STEP_DEG / 2):
        self.radius_m, self.tolerance_rad = radius_m, math.radians(tolerance_deg)
        self.blocked: list[tuple[float, float, float]] = []

    def reset(self) -> None:
        self.blocked.clear()

    def update(self, state: "PrivilegedState") -> None:
        if state.last_collided:
            self.blocked.append(state.pose)

    def get_state(self) -> list[list[float]]:
        return [list(pose) for pose in self.blocked]

    def set_state(self, state: list) -> None:
        self.blocked = [tuple(float(v) for v in pose) for pose in state]

    def is_blocked(self, x_m: float, y_m: float, heading_rad: float) -> bool:
        return any(math.hypot(x_m - bx, y_m - by) <= self.radius_m
                   and abs(wrap_rad(heading_rad - byaw)) < self.tolerance_rad for bx, by, byaw in self.blocked)


def greedy_step(field: DistanceField, grid: Any, pose: tuple[float, float, float],
                masks: tuple[np.ndarray, ...] = (), memory: CollisionMemory | None = None,
                forward_tolerance_deg: float = 0.0, far_turn: Action | None = None) -> Action | None:
    """One move down ``field``: forward when the current heading is (nearly) best, else a turn.

    "Nearly": the current heading's move ends at most ``HEADING_KEEP_M`` higher than the best
    heading's, or the best heading is at most ``forward_tolerance_deg`` away (and the current move
    still lowers the field). Turns go the short way; with ``far_turn`` (``TURN_LEFT`` or ``TURN_RIGHT``)
    a best heading more than ``SCAN_NEAR_STEPS`` turn steps away is turned to that way instead.
    Headings whose move would leave the first of ``masks`` (default: the grid's navigable cells) are
    skipped, then with the next mask if none is left; so are moves ``memory`` saw blocked here.
    Returns None when no heading lowers the field (at its minimum, or stuck).
    """
    x, y, yaw = pose
    here = field.at(x, y)
    n = int(round(360 / TURN_STEP_DEG))
    for mask in masks or (grid.navigable,):
        best_value, best_k, current_value = math.inf, None, math.inf
        for k in range(n):
            k_signed = k if k <= n // 2 else k - n
            heading = yaw + math.radians(k_signed * TURN_STEP_DEG)
            if not forward_is_clear(mask, grid, x, y, heading):
                continue
            if memory is not None and memory.is_blocked(x, y, heading):
                continue
            value = field.at(x + FORWARD_STEP_M * math.cos(heading), y + FORWARD_STEP_M * math.sin(heading))
            value += 1e-4 * abs(k_signed)  # ties go to the heading needing fewer turns
            if k == 0:
                current_value = value
            if value < best_value:
                best_value, best_k = value, k_signed
        if best_k is None or not best_value < here:
            continue
        close_enough = abs(best_k) * TURN_STEP_DEG <= forward_tolerance_deg + 1e-9
        if current_value < here and (current_value <= best_value + HEADING_KEEP_M or close_enough):
            return Action.MOVE_FORWARD
        if far_turn is not None and abs(best_k) > SCAN_NEAR_STEPS:
            return far_turn
        return Action.TURN_LEFT if best_k > 0 else Action.TURN_RIGHT
    return None


def move_to_goal(state: "PrivilegedState", memory: CollisionMemory | None,
                 forward_tolerance_deg: float = 0.0, arrived_m: float = ARRIVED_M,
                 stop_view_fraction: float | None = None) -> Action:
    """Down the planning field to the goal; within ``arrived_m`` of a viewpoint (or with no way on)
    face the object, STOP.

    Moves keep to the planning graph's roomy cells when they can, else to any navigable cell. With no
    improving move short of the goal it turns in place (a blocked robot looks for another way).
    ``forward_tolerance_deg``: as in ``greedy_step``; ``stop_view_fraction``: as in ``face_or_stop``.
    """
    if nearest_viewpoint_m(state) <= arrived_m:
        return face_or_stop(state, stop_view_fraction)
    masks = (state.planning_graph.navigable, state.grid.navigable)
    action = greedy_step(state.planning_field, state.grid, state.pose, masks, memory, forward_tolerance_deg)
    if action is not None:
        return action
    if nearest_viewpoint_m(state) <= SURE_SUCCESS_M:
        return face_or_stop(state, stop_view_fraction)
    return Action.TURN_LEFT


def face_or_stop(state: PrivilegedState, stop_view_fraction: float | None = None) -> Action:
    """At the goal: turn to face the nearest goal instance (within half a turn step), then STOP.

    With ``stop_view_fraction`` it STOPs at once when the goal covers at least that share of the
    frame (``PrivilegedState.goal_view_fraction``), however it is turned.
    """
    x, y, yaw = state.pose
    if len(state.instance_xy_m) == 0:
        return Action.STOP
    if stop_view_fraction is not None and state.goal_view_fraction >= stop_view_fraction:
        return Action.STOP
    d = state.instance_xy_m - np.array([x, y])
    nearest = d[int(np.argmin((d * d).sum(axis=1)))]
    target = math.atan2(nearest[1], nearest[0])
    if abs(math.degrees(wrap_rad(target - yaw))) <= FACING_TOLERANCE_DEG:
        return Action.STOP
    return turn_towards(yaw, target)


def nearest_viewpoint_m(state: PrivilegedState) -> float:
    d = state.viewpoints_xy_m - np.array(state.pose[:2])
    return float(np.sqrt((d * d).sum(axis=1)).min())


class ShortestPathTeacher:
    """Follows the goal's (clearance-weighted) shortest path to the nearest viewpoint, faces the
    object, STOPs."""

    name = "shortest-path"

    def __init__(self, seed: int = 0):
        self.seed = seed
        self.memory = CollisionMemory()

    def reset(self, state: PrivilegedState) -> None:
        self.memory.reset()

    def act(self, state: PrivilegedState) -> Action:
        self.memory.update(state)
        return move_to_goal(state, self.memory)

    def get_state(self) -> dict:
        return {"blocked": self.memory.get_state()}

    def set_state(self, saved: dict, state: PrivilegedState) -> None:
        self.memory.set_state(saved["blocked"])


class RandomTeacher:
    """Uniformly random among the four navigation actions (STOP included), seeded."""

    name = "random"

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)

    def reset(self, state: PrivilegedState) -> None:
        pass

    def act(self, state: PrivilegedState) -> Action:
        return Action(int(self.rng.integers(0, 4)))

    def get_state(self) -> dict:
        return {"rng": self.rng.bit_generator.state}

    def set_state(self, saved: dict, state: PrivilegedState) -> None:
        self.rng.bit_generator.state = saved["rng"]


TEACHERS: dict[str, str] = {
    "expert": "ovnav.nav.frontier:FrontierExplorer",
    "expert-tolerant": "ovnav.nav.frontier:TolerantFrontierExplorer",
    "expert-sighted": "ovnav.nav.frontier:SightedFrontierExplorer",
    "expert-view-stop": "ovnav.nav.frontier:ViewStopFrontierExplorer",
    "expert-forward": "ovnav.nav.frontier:ForwardSightedExplorer",
    "expert-scan": "ovnav.nav.frontier:ScanningSightedExplorer",
    "expert-scan-close": "ovnav.nav.frontier:CloseScanningExplorer",
    "expert-scan-inner": "ovnav.nav.frontier:InnerScanningExplorer",
    "expert-scan-ahead": "ovnav.nav.frontier:AheadScanningExplorer",
    "shortest-path": "ovnav.nav.teachers:ShortestPathTeacher",
    "random": "ovnav.nav.teachers:RandomTeacher",
}


def build_teacher(name: str, seed: int = 0) -> Teacher:
    """A teacher by name (see ``TEACHERS``)."""
    if name not in TEACHERS:
        raise UserError(f"unknown teacher {name!r}; choose one of: {', '.join(TEACHERS)}")
    module, cls = TEACHERS[name].split(":")
    return getattr(importlib.import_module(module), cls)(seed=seed)
