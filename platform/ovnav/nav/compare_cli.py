"""Compare two policies' evaluation records on the same episodes, with paired significance tests.

    platform compare new.json old.json [--names new old] [--alternative greater] [--json cmp.json]

Both files come from ``platform eval --json`` over the same episodes and seeds (same ``--episodes``,
``--start``, ``--n``, ``--seeds``). Success: the exact McNemar test on the episodes only one policy
solved (one-sided, "A solves more", unless ``--alternative`` says otherwise). SPL and collisions per
episode: paired t-tests, two-sided. Outcomes: how each policy's episodes ended
(``ovnav.nav.metrics.OUTCOMES``), where both records carry ``goal_first_seen_step``.
"""

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from ovnav.console import read_json_file, to_json
from ovnav.errors import UserError
from ovnav.nav.metrics import OUTCOMES, outcome_counts
from ovnav.nav.paired_tests import ALTERNATIVES, mcnemar_exact, paired_t


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("a", help="evaluation record A (platform eval --json)")
    parser.add_argument("b", help="evaluation record B, on the same episodes and seeds")
    parser.add_argument("--names", nargs=2, default=None, metavar=("A", "B"),
                        help="labels for the table (default: the records' file stems)")
    parser.add_argument("--alternative", choices=ALTERNATIVES, default="greater",
                        help="McNemar's alternative: greater = A solves more episodes than B")
    parser.add_argument("--json", dest="json_out", default=None, help="write the comparison here")


def read_eval_file(path: str | Path) -> dict[str, Any]:
    """The document of a ``platform eval --json`` file, with a non-empty ``episodes`` list."""
    doc = read_json_file(path, f"no such file; write it with 'platform eval ... --json {path}'")
    episodes = doc.get("episodes") if isinstance(doc, dict) else None
    if not isinstance(episodes, list) or not episodes:
        raise UserError(f"{path}: no 'episodes' list; pass a file written by 'platform eval --json'")
    return doc


def load_record(path: str | Path) -> dict[tuple[str, int], dict[str, Any]]:
    """(episode_id, seed) -> that episode's record, from a ``platform eval --json`` file."""
    records = {}
    for i, episode in enumerate(read_eval_file(path)["episodes"]):
        missing = {"episode_id", "seed", "success", "spl", "collisions"} - set(episode)
        if missing:
            raise UserError(f"{path}: episodes[{i}] lacks {', '.join(sorted(missing))}")
        records[(str(episode["episode_id"]), int(episode["seed"]))] = episode
    return records


def compare(a: dict[tuple[str, int], dict], b: dict[tuple[str, int], dict], names: tuple[str, str],
            alternative: str = "greater") -> dict[str, Any]:
    """The paired comparison of two ``load_record`` results over the same (episode, seed) keys."""
    if set(a) != set(b):
        only = sorted(set(a) ^ set(b))[:3]
        raise UserError(f"{names[0]} and {names[1]} were not evaluated on the same episodes and seeds "
                        f"(e.g. {', '.join(f'{e} seed {s}' for e, s in only)} is in one only); rerun "
                        "'platform eval' with the same --episodes, --start, --n and --seeds")
    keys = sorted(a)
    success = np.array([[bool(a[k]["success"]), bool(b[k]["success"])] for k in keys])
    only_a = int((success[:, 0] & ~success[:, 1]).sum())
    only_b = int((success[:, 1] & ~success[:, 0]).sum())
    result: dict[str, Any] = {
        "names": list(names), "episodes": len(keys),
        "sr": {"a": float(success[:, 0].mean()), "b": float(success[:, 1].mean()), "only_a": only_a,
               "only_b": only_b, "both": int((success[:, 0] & success[:, 1]).sum()),
               "mcnemar_p": mcnemar_exact(only_a, only_b, alternative), "alternative": alternative},
    }
    for metric in ("spl", "collisions"):
        va = np.array([float(a[k][metric]) for k in keys])
        vb = np.array([float(b[k][metric]) for k in keys])
        result[metric] = {"a": float(va.mean()), "b": float(vb.mean()), "paired_t_p": paired_t(va, vb),
                          "alternative": "two-sided"}
    if all("goal_first_seen_step" in r for r in (*a.values(), *b.values())):
        result["outcomes"] = {side: outcome_counts([(bool(r["success"]), bool(r.get("stopped")),
                                                     r["goal_first_seen_step"]) for r in records.values()])
                              for side, records in (("a", a), ("b", b))}
    return result


def table(result: dict) -> str:
    name_a, name_b = result["names"]
    sr = result["sr"]
    width = max(10, len(name_a), len(name_b))
    lines = [f"paired on {result['episodes']} episodes",
             f"{'':<12} {name_a:>{width}} {name_b:>{width}}  test",
             f"{'SR':<12} {sr['a']:>{width}.3f} {sr['b']:>{width}.3f}  McNemar exact ({sr['alternative']}): "
             f"only {name_a} {sr['only_a']}, only {name_b} {sr['only_b']}, p = {sr['mcnemar_p']:.3g}"]
    for metric in ("spl", "collisions"):
        row = result[metric]
        lines.append(f"{metric.upper() if metric == 'spl' else metric:<12} {row['a']:>{width}.3f} "
                     f"{row['b']:>{width}.3f}  paired t (two-sided): p = {row['paired_t_p']:.3g}")
    if "outcomes" in result:
        lines.append("")
        for name in OUTCOMES:
            lines.append(f"{name:<28} {result['outcomes']['a'][name]:>4} {result['outcomes']['b'][name]:>4}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    names = tuple(args.names) if args.names else (Path(args.a).stem, Path(args.b).stem)
    result = compare(load_record(args.a), load_record(args.b), names, args.alternative)
    print(table(result))
    if args.json_out:
        out = Path(args.json_out)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_text(to_json(result))
        tmp.replace(out)
        print(f"wrote {out}")
    return 0
