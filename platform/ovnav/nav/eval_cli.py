"""Evaluate a policy (a teacher or a checkpoint) on an episode file: SR, SPL, collisions.

    platform eval --policy shortest-path --episodes eps.json.gz --n 50 --seeds 3 --json result.json

Prints SR / SPL / collisions as mean +- std over seeds and a per-category table; ``--json`` writes
those plus every episode's record; top-down trajectory pictures of the first ``--pictures`` episodes
go next to it (``<json stem>_topdown/``) or into ``--pictures-dir``.
"""

import argparse
import functools
from pathlib import Path

from tqdm import tqdm

from ovnav.console import to_json
from ovnav.errors import UserError
from ovnav.nav import episodes as episode_io
from ovnav.nav.action_audit import summarise_audit
from ovnav.nav.env import EnvConfig
from ovnav.nav.evaluate import evaluate, save_pictures
from ovnav.nav.metrics import summarise
from ovnav.nav.stop_offset import OFFSETS, parse_arrivals, parse_offsets, sweep, sweep_table
from ovnav.paths import DEFAULT_POLICY
from ovnav.perception.predicted_masks import add_segmenter_arguments, segmenter_predicts, wrap_from_args
from ovnav.policy.temperature import add_temperature_arguments, temperature_from_args
from ovnav.sim.camera import PROFILES, parse_image_size
from ovnav.sim.odometry import parse_noise


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--policy", default=DEFAULT_POLICY,
                        help="expert, shortest-path, random, a checkpoint path or a shipped policy's name "
                             f"(default: {DEFAULT_POLICY}, the one in policies/)")
    parser.add_argument("--episodes", required=True, help="episode file (platform episodes generate)")
    parser.add_argument("--n", type=int, default=None, help="evaluate the first N episodes (default: all)")
    parser.add_argument("--start", type=int, default=0,
                        help="skip the file's first START episodes (e.g. those used to select a checkpoint)")
    parser.add_argument("--seeds", type=int, default=1, help="number of seeds (0..K-1)")
    parser.add_argument("--camera", default="ovon",
                        help=f"camera profile (ovnav.sim.camera: {', '.join(PROFILES)})")
    parser.add_argument("--image-size", default=None, metavar="WxH",
                        help="render at W x H pixels instead of the profile's (same FOV), e.g. 90x160: "
                             "a policy squashes frames to its own input size, so it sees nearly the same input")
    parser.add_argument("--text-encoder", default="minilm",
                        help="goal text encoder for teachers (a checkpoint uses the one it was trained with)")
    parser.add_argument("--json", dest="json_out", default=None, help="write the full result here")
    parser.add_argument("--pictures", type=int, default=4, help="top-down pictures of the first N episodes")
    parser.add_argument("--pictures-dir", default=None, help="where the pictures go")
    parser.add_argument("--max-steps", type=int, default=500)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_temperature_arguments(parser, seeded_by="the seed, 0..K-1 of --seeds")
    parser.add_argument("--workers", type=int, default=1,
                        help="episodes run in this many processes (the same records for checkpoints, greedy or "
                             "sampled, and for every teacher but random)")
    parser.add_argument("--audit-teacher", default=None, metavar="TEACHER",
                        help="have this teacher (expert, expert-tolerant, shortest-path) label every state the "
                             "policy acts in, and count its labels against the actions taken")
    parser.add_argument("--stop-margins", action="store_true",
                        help="a greedy checkpoint: also score what it would do with its STOP logit raised by each "
                             "--stop-offsets value, from this one run (exact; ovnav.nav.stop_offset), and keep the "
                             "steps this needs in the JSON records ('platform stop-sweep' pools such files)")
    parser.add_argument("--stop-offsets", default=",".join(f"{o:g}" for o in OFFSETS), metavar="B,B,...",
                        help="the STOP logit offsets --stop-margins scores")
    parser.add_argument("--arrival-stops", default="none", metavar="M,M,...",
                        help="the arrival STOP distances in metres --stop-margins scores with every offset (none: "
                             "off; PolicyConfig.arrival_stop_m)")
    parser.add_argument("--odometry-noise", default="none", metavar="SLIP,NOISE",
                        help="drive on drifting wheel odometry: per-wheel scale error std drawn each episode, and "
                             "relative noise std of every wheel increment, e.g. 0.02,0.05 (none: the true pose; "
                             "EnvConfig.odometry_noise)")
    add_segmenter_arguments(parser)


def table(summary: dict) -> str:
    lines = [
        f"episodes {summary['episodes'] // max(1, len(summary['seeds']))} x seeds {len(summary['seeds'])}",
        *(f"{k.upper():<10} {summary[k]['mean']:.3f} +- {summary[k]['std']:.3f}" for k in ("sr", "spl", "collisions")),
        "",
        f"{'category':<18} {'n':>4} {'SR':>6} {'SPL':>6} {'coll':>6}",
    ]
    for name, row in summary["per_category"].items():
        lines.append(f"{name:<18} {row['episodes']:>4} {row['sr']:>6.3f} {row['spl']:>6.3f} {row['collisions']:>6.2f}")
    lines += ["", f"{'start to goal':<18} {'n':>4} {'SR':>6} {'SPL':>6} {'coll':>6}"]
    for name, row in summary["per_distance"].items():
        lines.append(f"{name:<18} {row['episodes']:>4} {row['sr']:>6.3f} {row['spl']:>6.3f} {row['collisions']:>6.2f}")
    lines += ["", "outcomes: " + ", ".join(f"{name} {n}" for name, n in summary["outcomes"].items())]
    return "\n".join(lines)


def audit_table(teacher: str, audit: dict) -> str:
    """The audit's shares: what the policy did, what the teacher would have done, how often they agree."""
    names = list(audit["policy_share"])
    lines = [f"\naudited by {teacher} ({audit['steps']} steps): agreement {audit['agreement']:.3f}, "
             f"turns {audit['policy_turn_share']:.3f} of the policy's actions, "
             f"{audit['teacher_turn_share']:.3f} of the teacher's labels",
             f"{'action':<14} {'policy':>7} {'teacher':>8}"]
    lines += [f"{n:<14} {audit['policy_share'][n]:>7.3f} {audit['teacher_share'][n]:>8.3f}" for n in names]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    if args.workers < 1:
        raise UserError(f"--workers {args.workers}: give 1 or more processes")
    episodes = episode_io.load(args.episodes)
    if not 0 <= args.start < len(episodes):
        raise UserError(f"--start {args.start}: {args.episodes} has episodes 0..{len(episodes) - 1}")
    episodes = episodes[args.start:]
    if args.n is not None:
        episodes = episodes[: args.n]
    seeds = list(range(max(1, args.seeds)))
    temperature = temperature_from_args(args)
    offsets = parse_offsets(args.stop_offsets) if args.stop_margins else None
    arrivals = parse_arrivals(args.arrival_stops)
    odometry_noise = parse_noise(args.odometry_noise)
    config = EnvConfig(episodes=args.episodes, camera=args.camera, max_steps=args.max_steps,
                       text_encoder=args.text_encoder, image_size_px=parse_image_size(args.image_size),
                       teacher=args.audit_teacher, odometry_noise=odometry_noise)
    with tqdm(total=len(episodes) * len(seeds), desc=f"eval {args.policy}", disable=args.quiet,
              unit="ep") as bar:
        result = evaluate(config, episodes, args.policy, seeds, pictures=args.pictures, progress=bar.update,
                          wrap=functools.partial(wrap_from_args, args=args), workers=args.workers,
                          temperature=temperature, stop_margins=args.stop_margins,
                          predicted_masks=segmenter_predicts(args.segmenter))
    summary = summarise(result.results)
    print(table(summary))
    if offsets is not None:
        summary["stop_sweep"] = sweep(result.results, offsets, arrivals)
        print("\nwith STOP's logit raised by each offset (exact for this greedy run):\n"
              + sweep_table(summary["stop_sweep"]))
    if result.seg_metrics is not None:
        summary["segmentation"] = result.seg_metrics.summary()
        seg = summary["segmentation"]
        print(f"\nsegmenter {args.segmenter}: FPR {seg['fpr']:.3f}  FNR {seg['fnr']:.3f}  mIoU {seg['mean_iou']:.3f}")
    audit = summarise_audit([r.action_audit for r in result.results])
    if audit is not None:
        summary["teacher_audit"] = {"teacher": args.audit_teacher, **audit}
        print(audit_table(args.audit_teacher, audit))
    if args.json_out:
        out = Path(args.json_out)
        pictures_dir = Path(args.pictures_dir) if args.pictures_dir else out.with_name(out.stem + "_topdown")
        written = save_pictures(result, episodes, pictures_dir) if args.pictures else []
        doc = {"policy": args.policy, "sample": temperature > 0, "temperature": temperature,
               "episodes_file": args.episodes, "start": args.start, "camera": args.camera,
               "image_size": args.image_size,
               "segmenter": args.segmenter or "gt", "segmenter_image_size": args.segmenter_image_size,
               "segmenter_weights": None if args.segmenter_weights is None else str(args.segmenter_weights),
               "segmenter_thresholds": None if args.segmenter_thresholds is None else str(args.segmenter_thresholds),
               "lighting_seed": args.lighting_seed,
               "odometry_noise": None if odometry_noise is None else vars(odometry_noise),
               "summary": summary, "pictures": [str(p) for p in written],
               "episodes": [r.to_dict() for r in result.results]}
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_text(to_json(doc))
        tmp.replace(out)
        print(f"wrote {out}" + (f" and {len(written)} pictures in {pictures_dir}" if written else ""))
    return 0
