"""What a greedy checkpoint would score with its STOP logit raised by ``b``, for every ``b`` >= 0, from one run.

Raising STOP's logit by ``b`` changes a greedy policy's choice only to STOP, so the episode is the recorded
one up to the first step whose STOP margin (the best other action's log-probability minus STOP's) is at most
``b``, and ends there with a STOP. Only the steps that set a new lowest margin can be that first step, so an
episode keeps just those (``StopCandidates``); ``at_offset`` replays the end of the episode for one ``b`` and
``sweep`` summarises a run for several. A policy then takes the chosen offset through its config
(``PolicyConfig.stop_logit_offset``, ``platform policy stop-offset``). Exact for greedy runs only: with
``--sample`` or an env whose randomness depends on the steps taken, raising the logit changes more than the end.

The arrival STOP (``PolicyConfig.arrival_stop_m``: STOP within ``m`` metres of where the goal was seen,
``ovnav.policy.goal_memory``) also only adds STOPs, so it replays the same way from the steps that set a new least
distance to a seen goal point (``EpisodeResult.arrival_candidates``); with both, the episode ends at whichever fires
first. A record of a policy that already had an offset or an arrival STOP replays exactly only for offsets and
distances at least its own.
"""

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ovnav.errors import UserError
from ovnav.nav import metrics
from ovnav.nav.metrics import EpisodeResult

OFFSETS = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0)
"""The offsets ``platform eval --stop-margins`` summarises by default."""


def stop_margin(probs: np.ndarray) -> float:
    """(A,) action probabilities, STOP first -> log p(best other action) - log p(STOP); <= 0 where STOP wins."""
    logp = np.log(np.maximum(np.asarray(probs, np.float64), 1e-300))
    return float(np.max(logp[1:]) - logp[0])


@dataclass
class StopCandidates:
    """The steps of one episode at which a raised STOP logit could first win, as rows
    ``[step, margin, stop_would_succeed, path_m, collisions, distance_to_goal_m]`` (step counts from 0 and is the
    number of actions taken before it; the margins strictly fall down the rows)."""

    rows: list[list[float]] = field(default_factory=list)

    def observe(self, step: int, margin: float, stop_would_succeed: bool, path_m: float, collisions: int,
                distance_to_goal_m: float) -> None:
        """A step about to act: kept when its margin is below every earlier one."""
        if not self.rows or margin < self.rows[-1][1]:
            self.rows.append([step, margin, bool(stop_would_succeed), path_m, collisions, distance_to_goal_m])


def at_offset(result: EpisodeResult, offset: float, arrival_m: float | None = None) -> EpisodeResult:
    """The record of the episode ``result`` (a greedy run with ``stop_candidates``) had STOP's logit been ``offset``
    higher, and with ``arrival_m`` the arrival STOP at that distance (``arrival_candidates``)."""
    if result.stop_candidates is None:
        raise UserError(f"episode {result.episode_id} has no stop candidates; evaluate with --stop-margins")
    if offset < 0:
        raise UserError(f"STOP logit offset {offset}: only offsets >= 0 replay exactly")
    firsts = [next((r for r in result.stop_candidates if r[1] <= offset), None)]  # argmax ties go to STOP (index 0)
    if arrival_m is not None:
        if result.arrival_candidates is None:
            raise UserError(f"episode {result.episode_id} has no arrival candidates; evaluate a checkpoint with "
                            "--stop-margins in an env that gives the depth image")
        firsts.append(next((r for r in result.arrival_candidates if r[1] <= arrival_m), None))
    row = min((r for r in firsts if r is not None), key=lambda r: r[0], default=None)
    if row is None or (result.stopped and row[0] == result.steps - 1):
        return result  # the recorded episode, or the STOP it ended with anyway
    step, _, success, path_m, collisions, distance_m = row
    seen = result.goal_first_seen_step
    return replace(result, success=bool(success), spl=metrics.spl(bool(success), result.geodesic_distance_m, path_m),
                   steps=int(step) + 1, path_m=float(path_m), collisions=int(collisions), stopped=True,
                   final_distance_m=float(distance_m), closest_distance_m=None,
                   goal_first_seen_step=seen if seen is not None and seen <= step else None)


def sweep(results: list[EpisodeResult], offsets: tuple[float, ...] = OFFSETS,
          arrivals: tuple[float | None, ...] = (None,)) -> list[dict[str, Any]]:
    """Per offset and arrival STOP distance (None: off): ``{"offset", "arrival_m", "sr", "spl", "collisions",
    "outcomes", "per_distance"}`` over ``results`` (SR/SPL/collisions as the means of ``metrics.summarise``,
    ``per_distance`` its pooled rates per distance bin)."""
    rows = []
    for arrival_m in arrivals:
        for offset in offsets:
            summary = metrics.summarise([at_offset(r, offset, arrival_m) for r in results])
            rows.append({"offset": offset, "arrival_m": arrival_m,
                         **{k: summary[k]["mean"] for k in ("sr", "spl", "collisions")},
                         "outcomes": summary["outcomes"], "per_distance": summary["per_distance"]})
    return rows


def sweep_table(rows: list[dict[str, Any]]) -> str:
    """The rows of ``sweep`` as a text table."""
    lines = ["STOP offset  arrival m     SR    SPL  coll.  success  stop-outside  timeout-seen  timeout-unseen"]
    for row in rows:
        o = row["outcomes"]
        arrival = "off" if row.get("arrival_m") is None else f"{row['arrival_m']:.2f}"
        lines.append(f"{row['offset']:>11.2f} {arrival:>10} {row['sr']:6.3f} {row['spl']:6.3f} "
                     f"{row['collisions']:6.2f} "
                     f"{o['success']:8d} {o['stopped_outside_radius']:13d} {o['timed_out_after_seeing_goal']:13d} "
                     f"{o['timed_out_goal_never_seen']:15d}")
    return "\n".join(lines)


def parse_arrivals(text: str) -> tuple[float | None, ...]:
    """``"none,0.9,1"`` -> (None, 0.9, 1.0): arrival STOP distances in metres, each > 0, or ``none`` (off)."""
    values: list[float | None] = []
    for item in text.split(","):
        if item.strip().lower() == "none":
            values.append(None)
            continue
        try:
            value = float(item)
        except ValueError:
            raise UserError(f"arrival STOP distances {text!r}: give comma-separated metres or none, e.g. "
                            "none,0.9,1") from None
        if not (math.isfinite(value) and value > 0):
            raise UserError(f"arrival STOP distances {text!r}: {value} is not a distance > 0; each must be > 0 metres "
                            "or none")
        values.append(value)
    return tuple(values)


def parse_offsets(text: str) -> tuple[float, ...]:
    """``"0,0.5,1"`` -> (0.0, 0.5, 1.0); each offset finite and >= 0."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise UserError(f"STOP offsets {text!r}: give comma-separated numbers, e.g. 0,0.5,1") from None
    bad = [v for v in values if not math.isfinite(v) or v < 0]
    if bad:
        raise UserError(f"STOP offsets {text!r}: {bad[0]} is not a finite offset >= 0")
    return values
