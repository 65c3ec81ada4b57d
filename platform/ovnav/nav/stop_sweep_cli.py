"""Score STOP logit offsets over evaluation records of one greedy checkpoint, pooled over files.

    platform stop-sweep dev.json val.json [--offsets 0,0.5,1,1.5,2] [--json sweep.json]

Each file comes from ``platform eval --stop-margins --json`` (any episodes and seeds, one checkpoint);
the table gives SR, SPL, collisions and how the episodes end (``ovnav.nav.metrics.OUTCOMES``) had the
checkpoint's STOP logit been each offset higher, exactly (``ovnav.nav.stop_offset``). Choose the offset on
episodes you are free to tune on, then set it with ``platform policy stop-offset`` and judge it on others.
"""

import argparse
from pathlib import Path

from ovnav.console import read_json_file, to_json
from ovnav.errors import UserError
from ovnav.nav.metrics import EpisodeResult
from ovnav.nav.stop_offset import OFFSETS, parse_offsets, sweep, sweep_table


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("records", nargs="+", help="records of 'platform eval --stop-margins --json'")
    parser.add_argument("--offsets", default=",".join(f"{o:g}" for o in OFFSETS), metavar="B,B,...",
                        help="STOP logit offsets to score (each >= 0)")
    parser.add_argument("--json", dest="json_out", default=None, help="write the rows here")


def load_results(path: str | Path) -> tuple[str, list[EpisodeResult]]:
    """(the checkpoint it evaluated, its episode results) from a ``platform eval --stop-margins --json`` file."""
    doc = read_json_file(path, f"no such file; write it with 'platform eval ... --stop-margins --json {path}'")
    episodes = doc.get("episodes") if isinstance(doc, dict) else None
    if not isinstance(episodes, list) or not episodes:
        raise UserError(f"{path}: no 'episodes' list; pass a file written by 'platform eval --json'")
    if doc.get("sample") or any("stop_candidates" not in e for e in episodes):
        raise UserError(f"{path}: its episodes have no STOP margins; rerun 'platform eval' greedily with "
                        "--stop-margins")
    try:
        return str(doc.get("policy")), [EpisodeResult.from_dict(e) for e in episodes]
    except TypeError as err:
        raise UserError(f"{path}: an episode record is incomplete ({err})") from None


def run(args: argparse.Namespace) -> int:
    offsets = parse_offsets(args.offsets)
    loaded = [load_results(p) for p in args.records]
    policies = sorted({policy for policy, _ in loaded})
    if len(policies) > 1:
        raise UserError(f"the records evaluate different policies ({', '.join(policies)}); pool one checkpoint's")
    results = [r for _, rs in loaded for r in rs]
    rows = sweep(results, offsets)
    print(f"{policies[0]}: {len(results)} episodes from {len(loaded)} records\n" + sweep_table(rows))
    if args.json_out:
        out = Path(args.json_out)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_text(to_json({"policy": policies[0], "records": [str(p) for p in args.records],
                                "episodes": len(results), "rows": rows}))
        tmp.replace(out)
        print(f"wrote {out}")
    return 0
