"""Navigation metrics: success, SPL, collisions, and their aggregation over episodes and seeds.

Success: the agent called STOP within ``SUCCESS_RADIUS_M`` (straight-line distance on the floor) of
a goal viewpoint. SPL = S * l_opt / max(l_opt, l_path) with l_opt the geodesic start-to-nearest-
viewpoint distance and l_path the length the robot actually travelled. Collisions: the number of
forward moves the world reported as blocked.
"""

import math
from collections import defaultdict
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

SUCCESS_RADIUS_M = 0.25
MAX_EPISODE_STEPS = 500


def nearest_viewpoint_m(xy_m: tuple[float, float], viewpoints_xy_m: np.ndarray) -> float:
    """Straight-line metres from ``xy_m`` to the nearest of (N, 2) viewpoints."""
    d = np.asarray(viewpoints_xy_m, np.float64).reshape(-1, 2) - np.asarray(xy_m, np.float64)
    return float(np.sqrt((d * d).sum(axis=1)).min())


def is_success(stopped: bool, xy_m: tuple[float, float], viewpoints_xy_m: np.ndarray,
               radius_m: float = SUCCESS_RADIUS_M) -> bool:
    """STOP within ``radius_m`` of a viewpoint (the boundary counts as success)."""
    return bool(stopped) and nearest_viewpoint_m(xy_m, viewpoints_xy_m) <= radius_m


def spl(success: bool, optimal_m: float, path_m: float) -> float:
    """Success weighted by path length: S * l_opt / max(l_opt, l_path)."""
    if not success:
        return 0.0
    denominator = max(optimal_m, path_m)
    return 1.0 if denominator <= 0.0 else float(optimal_m / denominator)


@dataclass(frozen=True)
class EpisodeResult:
    episode_id: str
    scene: str
    category: str
    goal_text: str
    success: bool
    spl: float
    collisions: int
    steps: int
    path_m: float
    geodesic_distance_m: float
    final_distance_m: float
    """Geodesic metres to the nearest goal viewpoint at the end; ``inf`` (null in the JSON records) when
    the robot ended where the navigable grid does not reach, e.g. a pocket it squeezed into through a
    gap narrower than the grid allows."""
    seed: int
    stopped: bool
    closest_distance_m: float | None = None
    """The least geodesic distance to a goal viewpoint over the episode (None in older records)."""
    goal_first_seen_step: int | None = None
    """The first step the goal was in view (ground-truth mask, ``env.py``); None if it never was."""
    action_audit: list[list[int]] | None = None
    """(A, A) counts, row = a teacher's label, column = the action taken (``ovnav.nav.action_audit``);
    None unless the evaluation audited the policy."""
    stop_candidates: list[list[float]] | None = None
    """The steps at which a raised STOP logit could first win (``ovnav.nav.stop_offset.StopCandidates``);
    None unless the evaluation recorded STOP margins."""
    arrival_candidates: list[list[float]] | None = None
    """The steps at which an arrival STOP could first fire (``ovnav.nav.stop_offset.StopCandidates`` over the
    distance to where the goal was seen, ``ovnav.policy.goal_memory``); None unless the evaluation recorded STOP
    margins with a depth image (and in older records)."""

    def to_dict(self) -> dict[str, Any]:
        record = asdict(self)
        for optional in ("action_audit", "stop_candidates", "arrival_candidates"):
            if record[optional] is None:
                del record[optional]
        return record

    @classmethod
    def from_dict(cls, record: dict[str, Any]) -> "EpisodeResult":
        """The inverse of ``to_dict`` (a JSON record: a null ``final_distance_m``, or a null distance in a row of
        ``stop_candidates``, is ``inf``)."""
        names = {f.name for f in fields(cls)}
        values = {k: v for k, v in record.items() if k in names}
        if values.get("final_distance_m", 0.0) is None:
            values["final_distance_m"] = math.inf
        for key in ("stop_candidates", "arrival_candidates"):
            if values.get(key) is not None:
                values[key] = [[math.inf if x is None else x for x in row] for row in values[key]]
        return cls(**values)


def _mean_std(values: list[float]) -> dict[str, float]:
    arr = np.asarray(values, np.float64)
    if arr.size == 0:
        return {"mean": math.nan, "std": math.nan}
    return {"mean": float(arr.mean()), "std": float(arr.std(ddof=1)) if arr.size > 1 else 0.0}


def _rates(results: list[EpisodeResult]) -> dict[str, float]:
    return {
        "sr": float(np.mean([r.success for r in results])),
        "spl": float(np.mean([r.spl for r in results])),
        "collisions": float(np.mean([r.collisions for r in results])),
        "episodes": len(results),
    }


OUTCOMES = ("success", "stopped_outside_radius", "timed_out_after_seeing_goal", "timed_out_goal_never_seen")
"""How an episode ended; the three failures say whether to work on stopping, approach or search."""


def outcome(success: bool, stopped: bool, goal_first_seen_step: int | None) -> str:
    """One of ``OUTCOMES`` (the fields of ``EpisodeResult``): success; a STOP outside the radius; the
    step limit, with the goal seen at ``goal_first_seen_step`` or never in view (None)."""
    if success:
        return "success"
    if stopped:
        return "stopped_outside_radius"
    return "timed_out_goal_never_seen" if goal_first_seen_step is None else "timed_out_after_seeing_goal"


def outcome_counts(ends: list[tuple[bool, bool, int | None]]) -> dict[str, int]:
    """How many of ``ends`` ((success, stopped, goal_first_seen_step) per episode) fall in each ``OUTCOMES``."""
    names = [outcome(*end) for end in ends]
    return {name: names.count(name) for name in OUTCOMES}


DISTANCE_BIN_EDGES_M = (2.0, 4.0, 6.0, 8.0)
"""``summarise``'s ``per_distance`` bins of the start's geodesic distance to the goal: 0-2, 2-4, 4-6, 6-8, 8+ m."""


DISTANCE_BINS = (*(f"{lo:g}-{hi:g} m" for lo, hi in zip((0.0, *DISTANCE_BIN_EDGES_M), DISTANCE_BIN_EDGES_M)),
                 f"{DISTANCE_BIN_EDGES_M[-1]:g}+ m")
"""The bins' names, nearest first."""


def distance_bin(geodesic_distance_m: float) -> str:
    """The ``DISTANCE_BINS`` name of a start-to-goal geodesic distance (a bin holds its lower edge)."""
    return DISTANCE_BINS[int(np.searchsorted(DISTANCE_BIN_EDGES_M, geodesic_distance_m, side="right"))]


def summarise(results: list[EpisodeResult]) -> dict[str, Any]:
    """SR, SPL and collisions per episode as mean and std over seeds (std of the per-seed means,
    ddof 1), the same pooled per category and per ``distance_bin`` of the start (``per_distance``,
    nearest first, only bins that hold episodes), the number of episodes, and ``outcomes``: the count
    of each ``OUTCOMES`` entry over all episodes."""
    by_seed: dict[int, list[EpisodeResult]] = defaultdict(list)
    by_category: dict[str, list[EpisodeResult]] = defaultdict(list)
    by_distance: dict[str, list[EpisodeResult]] = defaultdict(list)
    for r in results:
        by_seed[r.seed].append(r)
        by_category[r.category].append(r)
        by_distance[distance_bin(r.geodesic_distance_m)].append(r)
    per_seed = {seed: _rates(rs) for seed, rs in sorted(by_seed.items())}
    return {
        "episodes": len(results),
        "seeds": sorted(by_seed),
        **{k: _mean_std([s[k] for s in per_seed.values()]) for k in ("sr", "spl", "collisions")},
        "per_seed": per_seed,
        "per_category": {c: _rates(rs) for c, rs in sorted(by_category.items())},
        "per_distance": {b: _rates(by_distance[b]) for b in DISTANCE_BINS if b in by_distance},
        "outcomes": outcome_counts([(r.success, r.stopped, r.goal_first_seen_step) for r in results]),
    }
