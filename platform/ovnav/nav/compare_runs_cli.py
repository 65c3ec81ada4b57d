"""Compare two training recipes, several runs (seeds) each, on the same episodes: mean +- std and t-tests.

    platform compare-runs --a s35.json s38.json --b s36.json s39.json [--names input no-input] [--offset 2.5]
        [--json cmp.json]

Each file is one run's ``platform eval --json`` record, all over the same episodes and seeds. Per run: SR,
SPL and collisions per episode; per recipe: their mean +- std over its runs (ddof 1). With ``--offset b``
every record is scored as if its checkpoint's STOP logit were ``b`` higher (records of ``platform eval
--stop-margins``, replayed exactly by ``ovnav.nav.stop_offset``). Two one-sided tests of "A is better"
(higher SR and SPL, fewer collisions):

- across runs: Student's unpaired t-test of the per-run means. The run is the unit, so it asks whether a
  new run of A would beat a new run of B; with two or three runs a side it needs a large gap.
- across episodes: each episode's success, SPL and collisions averaged over a recipe's runs, then a paired
  t-test over the episodes. It holds these runs fixed: more power, but it says nothing about other seeds.
"""

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from ovnav.atomic_io import write_text_atomic
from ovnav.console import to_json
from ovnav.errors import UserError
from ovnav.nav.compare_cli import read_eval_file
from ovnav.nav.metrics import EpisodeResult
from ovnav.nav.paired_tests import paired_t, unpaired_t
from ovnav.nav.stop_offset import at_offset

METRICS = (("sr", "greater"), ("spl", "greater"), ("collisions", "less"))
"""Each metric with the alternative that means "A is better"."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--a", nargs="+", required=True, metavar="RECORD",
                        help="recipe A: one 'platform eval --json' record per training run")
    parser.add_argument("--b", nargs="+", required=True, metavar="RECORD",
                        help="recipe B: its runs' records, on the same episodes and seeds as A's")
    parser.add_argument("--names", nargs=2, default=("A", "B"), metavar=("A", "B"), help="labels for the table")
    parser.add_argument("--offset", type=float, default=None, metavar="B",
                        help="score every record with its STOP logit B higher (records of --stop-margins)")
    parser.add_argument("--arrival-m", type=float, default=None, metavar="M",
                        help="with --offset: also with the arrival STOP at M metres (PolicyConfig.arrival_stop_m)")
    parser.add_argument("--json", dest="json_out", default=None, help="write the comparison here")


def load_run(path: str | Path, offset: float | None,
             arrival_m: float | None = None) -> dict[tuple[str, int], EpisodeResult]:
    """(episode_id, seed) -> the episode's result in one record, replayed at ``offset`` (and the arrival STOP at
    ``arrival_m``) when it is given."""
    doc = read_eval_file(path)
    if offset is not None and doc.get("sample"):
        raise UserError(f"{path}: its actions were sampled, so --offset cannot replay it; compare greedy records")
    runs = {}
    for i, record in enumerate(doc["episodes"]):
        try:
            result = EpisodeResult.from_dict(record)
        except TypeError as err:
            raise UserError(f"{path}: episodes[{i}] is incomplete ({err}); pass a file of "
                            "'platform eval --json'") from None
        if offset is not None:
            if result.stop_candidates is None:
                raise UserError(f"{path}: episodes[{i}] has no STOP margins, so --offset cannot replay it; rerun "
                                "'platform eval' greedily with --stop-margins, or leave --offset out")
            result = at_offset(result, offset, arrival_m)
        runs[(result.episode_id, result.seed)] = result
    return runs


def _per_episode(run: dict[tuple[str, int], EpisodeResult], keys: list, metric: str) -> np.ndarray:
    """(E,) the ``metric`` of each episode of ``keys``."""
    return np.array([float(getattr(run[k], "success" if metric == "sr" else metric)) for k in keys])


def compare_runs(a: dict[str, dict], b: dict[str, dict], names: tuple[str, str],
                 stop_offset: float | None = None, arrival_m: float | None = None) -> dict[str, Any]:
    """The comparison of recipe A's runs (record path -> ``load_run`` result, at ``stop_offset``) with B's."""
    runs = {**{("a", p): r for p, r in a.items()}, **{("b", p): r for p, r in b.items()}}
    keys = sorted(next(iter(runs.values())))
    for (_, path), run in runs.items():
        if set(run) != set(keys):
            first = next(iter(a))
            raise UserError(f"{path} and {first} were not evaluated on the same episodes and seeds; rerun "
                            "'platform eval' with the same --episodes, --start, --n and --seeds")
    per_episode = {(side, path): {m: _per_episode(run, keys, m) for m, _ in METRICS}
                   for (side, path), run in runs.items()}
    result: dict[str, Any] = {"names": list(names), "episodes": len(keys), "stop_offset": stop_offset,
                              "arrival_m": arrival_m, "recipes": {}, "tests": {}}
    for side, name in zip(("a", "b"), names):
        rows = [{"record": str(path), **{m: float(v[m].mean()) for m, _ in METRICS}}
                for (s, path), v in per_episode.items() if s == side]
        result["recipes"][side] = {
            "name": name, "runs": rows,
            **{m: {"mean": float(np.mean([r[m] for r in rows])),
                   "std": float(np.std([r[m] for r in rows], ddof=1)) if len(rows) > 1 else 0.0}
               for m, _ in METRICS}}
    for metric, alternative in METRICS:
        by_run = [[r[metric] for r in result["recipes"][side]["runs"]] for side in ("a", "b")]
        by_episode = [np.mean([v[metric] for (s, _), v in per_episode.items() if s == side], axis=0)
                      for side in ("a", "b")]
        result["tests"][metric] = {"alternative": alternative,
                                   "across_runs_p": unpaired_t(by_run[0], by_run[1], alternative),
                                   "across_episodes_p": paired_t(by_episode[0], by_episode[1], alternative)}
    return result


def _p(value: float) -> str:
    return "n/a" if np.isnan(value) else f"{value:.3g}"


def _label(record: str) -> str:
    """A record's folder and file name: runs' records often share the file name."""
    return "/".join(Path(record).parts[-2:])


def table(result: dict) -> str:
    """The result of ``compare_runs`` as text: a row per run, mean +- std per recipe, then the tests."""
    width = max(12, *(len(_label(r["record"])) for side in "ab" for r in result["recipes"][side]["runs"]),
                *(len(n) + 9 for n in result["names"]))
    offset = result["stop_offset"]
    arrival = result.get("arrival_m")
    lines = [f"{result['episodes']} episodes" + ("" if offset is None else f", STOP logit offset {offset:g}")
             + ("" if arrival is None else f", arrival STOP {arrival:g} m"),
             f"{'':<{width}}              SR             SPL      collisions"]
    for side in "ab":
        recipe = result["recipes"][side]
        for row in recipe["runs"]:
            lines.append(f"{_label(row['record']):<{width}} {row['sr']:15.3f} {row['spl']:15.3f} "
                         f"{row['collisions']:15.2f}")
        n = len(recipe["runs"])
        lines.append(f"{recipe['name'] + f' ({n} run' + ('s)' if n > 1 else ')'):<{width}} " + " ".join(
            f"{recipe[m]['mean']:7.3f} +- {recipe[m]['std']:.3f}" for m, _ in METRICS))
    a, b = result["names"]
    lines.append(f"one-sided tests of '{a} is better than {b}' (higher SR and SPL, fewer collisions):")
    for test, label in (("across_runs_p", "across runs (unpaired t)"),
                        ("across_episodes_p", "across episodes (paired t of run means)")):
        lines.append(f"  {label:<40} " + "  ".join(f"{m} p = {_p(result['tests'][m][test])}" for m, _ in METRICS))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    if args.offset is not None and not args.offset >= 0:
        raise UserError(f"--offset {args.offset}: only STOP logit offsets >= 0 replay exactly")
    if args.arrival_m is not None and (args.offset is None or not args.arrival_m > 0):
        raise UserError(f"--arrival-m {args.arrival_m}: give a distance > 0 together with --offset (0 for none)")
    a = {p: load_run(p, args.offset, args.arrival_m) for p in args.a}
    b = {p: load_run(p, args.offset, args.arrival_m) for p in args.b}
    if set(a) & set(b):
        raise UserError(f"{sorted(set(a) & set(b))[0]} is given for both recipes; each run belongs to one")
    result = compare_runs(a, b, tuple(args.names), args.offset, args.arrival_m)
    print(table(result))
    if args.json_out:
        print(f"wrote {write_text_atomic(args.json_out, to_json(result))}")
    return 0
