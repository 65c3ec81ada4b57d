"""Score STOP logit offsets over evaluation records of one greedy checkpoint, pooled over files.

    platform stop-sweep dev.json val.json [--offsets 0,0.5,1,1.5,2] [--arrival-stops none,0.9,1] [--json sweep.json]

Each file comes from ``platform eval --stop-margins --json`` (any episodes and seeds, one checkpoint);
the table gives SR, SPL, collisions and how the episodes end (``ovnav.nav.metrics.OUTCOMES``) had the
checkpoint's STOP logit been each offset higher, and with each arrival STOP distance (``--arrival-stops``), exactly
(``ovnav.nav.stop_offset``). Choose them on episodes you are free to tune on, then set them with ``platform policy
stop-offset`` and judge them on others.
"""

import argparse
from pathlib import Path

from ovnav.atomic_io import write_text_atomic
from ovnav.console import to_json
from ovnav.errors import UserError
from ovnav.nav.compare_cli import read_eval_file
from ovnav.nav.metrics import EpisodeResult
from ovnav.nav.stop_offset import OFFSETS, parse_arrivals, parse_offsets, sweep, sweep_table


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("records", nargs="+", help="records of 'platform eval --stop-margins --json'")
    parser.add_argument("--offsets", default=",".join(f"{o:g}" for o in OFFSETS), metavar="B,B,...",
                        help="STOP logit offsets to score (each >= 0)")
    parser.add_argument("--arrival-stops", default="none", metavar="M,M,...",
                        help="arrival STOP distances in metres to score with every offset (none: off; "
                             "PolicyConfig.arrival_stop_m)")
    parser.add_argument("--json", dest="json_out", default=None, help="write the rows here")


def load_results(path: str | Path) -> tuple[str, list[EpisodeResult]]:
    """(the checkpoint it evaluated, its episode results) from a ``platform eval --stop-margins --json`` file."""
    doc = read_eval_file(path)
    episodes = doc["episodes"]
    if doc.get("sample") or any("stop_candidates" not in e for e in episodes):
        raise UserError(f"{path}: its episodes have no STOP margins; rerun 'platform eval' greedily with "
                        "--stop-margins")
    try:
        return str(doc.get("policy")), [EpisodeResult.from_dict(e) for e in episodes]
    except TypeError as err:
        raise UserError(f"{path}: an episode record is incomplete ({err})") from None


def run(args: argparse.Namespace) -> int:
    offsets, arrivals = parse_offsets(args.offsets), parse_arrivals(args.arrival_stops)
    loaded = [load_results(p) for p in args.records]
    policies = sorted({policy for policy, _ in loaded})
    if len(policies) > 1:
        raise UserError(f"the records evaluate different policies ({', '.join(policies)}); pool one checkpoint's")
    results = [r for _, rs in loaded for r in rs]
    rows = sweep(results, offsets, arrivals)
    print(f"{policies[0]}: {len(results)} episodes from {len(loaded)} records\n" + sweep_table(rows))
    if args.json_out:
        out = write_text_atomic(args.json_out, to_json({"policy": policies[0], "records": list(args.records),
                                                        "episodes": len(results), "rows": rows}))
        print(f"wrote {out}")
    return 0
