"""Object-goal episode datasets: generate a split from scenes, or summarise an episode file.

    platform episodes generate --scenes apartment_0 apartment_1 --split val_unseen --n 100 --seed 0 --out eps.json.gz
    platform episodes info eps.json.gz [--json]

``--scenes`` takes shipped scene names, MJCF files or directories of them. ``--disjoint-from`` names
episode files whose scenes must not be reused (e.g. the train file when making val_seen).
"""

import argparse
from collections import Counter

from ovnav.console import emit
from ovnav.errors import UserError
from ovnav.nav import episodes as episode_io
from ovnav.nav.episodes import SPLITS
from ovnav.nav.generate import GenerateConfig, generate, scene_names, scene_sha256


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", required=True)
    gen = sub.add_parser("generate", help="generate a split's episodes from scenes",
                         formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    gen.add_argument("--scenes", nargs="+", required=True, help="scene names, MJCF files or directories")
    gen.add_argument("--split", choices=SPLITS, required=True)
    gen.add_argument("--n", type=int, default=100, help="number of episodes")
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--out", required=True, help="output file (.json or .json.gz)")
    gen.add_argument("--camera", default="ovon", help="camera profile the viewpoints are checked for")
    gen.add_argument("--min-distance", type=float, default=1.0, help="minimum geodesic start-goal metres")
    gen.add_argument("--max-distance", type=float, default=30.0, help="maximum geodesic start-goal metres")
    gen.add_argument("--disjoint-from", nargs="*", default=[], help="episode files whose scenes must not be used")
    gen.add_argument("--json", action="store_true", help="print the summary as JSON")
    info = sub.add_parser("info", help="summarise an episode file")
    info.add_argument("file")
    info.add_argument("--json", action="store_true")


def summary(episodes: list[episode_io.Episode], split: str) -> dict:
    return {
        "split": split,
        "episodes": len(episodes),
        "scenes": dict(sorted(Counter(e.scene for e in episodes).items())),
        "categories": dict(sorted(Counter(e.goal_set.category for e in episodes).items())),
        "goal_texts": sorted({e.goal_text for e in episodes}),
        "geodesic_distance_m": {
            "min": min(e.geodesic_distance_m for e in episodes),
            "mean": sum(e.geodesic_distance_m for e in episodes) / len(episodes),
            "max": max(e.geodesic_distance_m for e in episodes),
        },
    }


def run(args: argparse.Namespace) -> int:
    if args.action == "info":
        episodes, split, _ = episode_io.load_with_info(args.file)
        emit(summary(episodes, split), args.json)
        return 0
    scenes = scene_names(args.scenes)
    for other in args.disjoint_from:
        used = {e.scene for e in episode_io.load(other)} & set(scenes)
        if used:
            raise UserError(f"--disjoint-from {other}: scenes {', '.join(sorted(used))} are used there too; "
                            "pick other scenes for this split")
    config = GenerateConfig(split=args.split, n=args.n, seed=args.seed, min_distance_m=args.min_distance,
                            max_distance_m=args.max_distance, camera=args.camera)
    episodes = generate(scenes, config)
    info = {"generator": "ovnav.nav.generate", "seed": args.seed, "scenes": scenes, "camera": args.camera,
            "min_distance_m": args.min_distance, "max_distance_m": args.max_distance,
            "scene_sha256": {s: scene_sha256(s) for s in scenes}}
    path = episode_io.save(args.out, episodes, args.split, info)
    result = summary(episodes, args.split) | {"out": str(path)}
    emit(result, args.json, text=f"wrote {len(episodes)} {args.split} episodes to {path}")
    return 0
