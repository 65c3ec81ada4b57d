"""The appendix Table H analog: navigating on predicted goal masks, uncalibrated to fine-tuned.

    platform experiment predicted-masks --policy ovsegdt --segmenter embedded \\
        --train-episodes scenes/episodes/train.json.gz --episodes scenes/episodes/val_unseen.json.gz \\
        --seeds 3 --finetune-steps 15000 --out exp/table_h

Variants (each evaluated greedily on the first ``--eval-n`` episodes, once per seed):

- ``uncalibrated``: the GT-trained policy on the segmenter's masks at its default threshold;
- ``calibrated``: the same with the per-category thresholds (``platform calibrate``);
- ``fine-tuned``: PPO fine-tuning on calibrated predicted masks from the GT-trained policy
  (``platform train --algo ppo --init POLICY --segmenter S --lr 1.5e-5``; GT still drives r_sem
  and L_seg, the mask encoder is frozen), one run per seed. ``--finetune-algo dagger`` fine-tunes
  by imitating the teacher on the states the student visits instead;
- ``fine-tuned+lighting``: fine-tuned and evaluated under the H.1 lighting augmentation.

The two variants without training differ across seeds only in the env's seeded randomness, so
their spread may be zero; the fine-tuned variants vary by training seed. ``results.json`` and
``table.md`` hold SR, SPL, FPR and FNR (mean +- std over seeds) and one-sided unpaired t-tests
(scipy) between consecutive variants (H1: the later variant has higher SR, lower FPR/FNR).
"""

import argparse
import functools
import hashlib
import json
from pathlib import Path

import numpy as np

from ovnav.atomic_io import write_text_atomic
from ovnav.console import emit, to_json
from ovnav.errors import UserError

VARIANTS = ("uncalibrated", "calibrated", "fine-tuned", "fine-tuned+lighting")
METRICS = (("sr", "greater"), ("spl", "greater"), ("fpr", "less"), ("fnr", "less"))
LIGHTING_EVAL_SEED = 1000
"""Eval seed s runs under lighting seed LIGHTING_EVAL_SEED + s (never a training lighting seed)."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ovnav.paths import DEFAULT_POLICY

    p.add_argument("--policy", default=DEFAULT_POLICY, help="the policy trained on GT masks (dir or shipped name)")
    p.add_argument("--segmenter", default="embedded", help="segmenter backend (embedded, yoloe)")
    p.add_argument("--segmenter-weights", type=Path, default=None, help="the segmenter's weights file or folder")
    p.add_argument("--thresholds", type=Path, default=None,
                   help="calibrated thresholds JSON (default: thresholds.json beside the segmenter)")
    p.add_argument("--train-episodes", type=Path, required=True, help="episodes to fine-tune on")
    p.add_argument("--episodes", type=Path, required=True, help="evaluation episodes (e.g. val_unseen)")
    p.add_argument("--seeds", type=int, default=3, help="seeds per variant (paper: 3)")
    p.add_argument("--finetune-steps", type=int, default=15_000, help="env steps per fine-tuning run (paper: 15M)")
    p.add_argument("--finetune-lr", type=float, default=1.5e-5, help="fine-tuning learning rate (paper: 1.5e-5)")
    p.add_argument("--finetune-algo", choices=("ppo", "dagger"), default="ppo",
                   help="fine-tuning algorithm (paper: ppo)")
    p.add_argument("--envs", type=int, default=4, help="envs per fine-tuning run")
    p.add_argument("--eval-n", type=int, default=50, help="evaluation episodes (the first N)")
    p.add_argument("--max-steps", type=int, default=500, help="evaluation episode step cap")
    p.add_argument("--workers", type=int, default=1, help="evaluation processes (episodes are dealt to them)")
    p.add_argument("--image-size", default=None, metavar="WxH", help="render size for fine-tuning and eval")
    p.add_argument("--segmenter-image-size", default=None, metavar="WxH",
                   help="the segmenter's view at this size in evaluation (see platform eval)")
    p.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    p.add_argument("--train-arg", action="append", default=[],
                   help="extra option for every fine-tuning 'platform train' (repeat; e.g. --train-arg=--in-process)")
    p.add_argument("--out", type=Path, required=True, help="experiment folder")
    p.add_argument("--json", action="store_true", help="print results.json instead of the table")


def finetune(args: argparse.Namespace, policy: Path, seed: int, lighting: bool) -> Path:
    """One fine-tuning run on predicted masks (resumed if interrupted); returns its policy dir."""
    from ovnav.learning.experiment_cli import run_training

    name = f"ft-lighting-s{seed}" if lighting else f"ft-s{seed}"
    cmd = ["--algo", args.finetune_algo, "--init", str(policy), "--seed", str(seed),
           "--steps", str(args.finetune_steps), "--envs", str(args.envs), "--lr", str(args.finetune_lr),
           "--episodes", str(args.train_episodes), "--segmenter", args.segmenter, *args.train_arg]
    if args.thresholds:
        cmd += ["--segmenter-thresholds", str(args.thresholds)]
    if args.segmenter_weights:
        cmd += ["--segmenter-weights", str(args.segmenter_weights)]
    if lighting:
        cmd += ["--lighting-seed", str(seed)]
    if args.image_size:
        cmd += ["--image-size", args.image_size]
    return run_training(cmd, args.out / "runs" / name, f"the fine-tuning {name}") / "policy"


def evaluate_variant(args: argparse.Namespace, variant: str, policy: Path, seed: int, thresholds: str | None,
                     lighting_seed: int | None) -> dict:
    """SR, SPL, collisions, FPR, FNR and mIoU of one policy on predicted masks, eval seed ``seed``.

    Each evaluation is kept in ``OUT/scores/`` with its per-episode records and the settings it ran
    under (the policy's weights by hash); a rerun of the experiment reuses it when they match.
    """
    weights = hashlib.sha256((policy / "model.safetensors").read_bytes()).hexdigest()
    settings = {"policy": str(policy), "weights_sha256": weights, "seed": seed, "thresholds": thresholds,
                "lighting_seed": lighting_seed, "episodes": str(args.episodes), "eval_n": args.eval_n,
                "max_steps": args.max_steps, "image_size": args.image_size, "segmenter": args.segmenter,
                "segmenter_weights": str(args.segmenter_weights) if args.segmenter_weights else None}
    if args.segmenter_image_size is not None:  # absent otherwise, so earlier records still match
        settings["segmenter_image_size"] = args.segmenter_image_size
    record = args.out / "scores" / f"{variant}-s{seed}.json"
    if record.exists():
        saved = json.loads(record.read_text(encoding="utf-8"))
        if saved["settings"] == settings:  # an undefined rate is stored as null and read back as NaN
            return {key: float("nan") if value is None else value for key, value in saved["scores"].items()}
    scores, episodes = _evaluate(args, policy, seed, thresholds, lighting_seed)
    record.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(record, to_json({"settings": settings, "scores": scores, "episodes": episodes}) + "\n")
    return scores


def _evaluate(args: argparse.Namespace, policy: Path, seed: int, thresholds: str | None,
              lighting_seed: int | None) -> tuple[dict, list[dict]]:
    from ovnav.nav.env import EnvConfig
    from ovnav.nav.episodes import load
    from ovnav.nav.evaluate import evaluate
    from ovnav.nav.metrics import summarise
    from ovnav.perception.predicted_masks import segmenter_predicts, wrap_env
    from ovnav.sim.camera import parse_image_size

    episodes = load(args.episodes)[: args.eval_n]
    config = EnvConfig(episodes=str(args.episodes), image_size_px=parse_image_size(args.image_size),
                       max_steps=args.max_steps)
    wrap = functools.partial(wrap_env, segmenter=args.segmenter, weights=args.segmenter_weights,
                             thresholds=thresholds, lighting_seed=lighting_seed,
                             segmenter_image_size_px=parse_image_size(args.segmenter_image_size))
    run = evaluate(config, episodes, str(policy), [seed], wrap=wrap, workers=args.workers,
                   predicted_masks=segmenter_predicts(args.segmenter))
    summary, seg = summarise(run.results), run.seg_metrics.summary()
    scores = {"sr": summary["sr"]["mean"], "spl": summary["spl"]["mean"],
              "collisions": summary["collisions"]["mean"], "fpr": seg["fpr"], "fnr": seg["fnr"],
              "mean_iou": seg["mean_iou"], "episodes": len(run.results)}
    return scores, [r.to_dict() for r in run.results]


def t_tests(per_seed: dict[str, list[dict]]) -> list[dict]:
    """One-sided unpaired t-tests between consecutive variants (H1: the later one is better)."""
    from scipy.stats import ttest_ind

    names = [v for v in VARIANTS if v in per_seed]
    rows = []
    for before, after in zip(names, names[1:]):
        for metric, side in METRICS:
            xa, xb = [s[metric] for s in per_seed[after]], [s[metric] for s in per_seed[before]]
            if len(xa) < 2 or len(xb) < 2:
                continue
            if np.ptp(xa) == 0 and np.ptp(xb) == 0:  # no spread at all: the t statistic is undefined
                p = float("nan")
            else:
                p = float(ttest_ind(xa, xb, alternative=side).pvalue)
            rows.append({"pair": f"{after}>{before}", "metric": metric, "alternative": side, "p_value": p})
    return rows


def _mean_std(values: list[float]) -> str:
    return f"{np.mean(values):.3f} +- {np.std(values, ddof=1) if len(values) > 1 else 0.0:.3f}"


def write_table(results: dict, path: Path) -> None:
    lines = [f"# Predicted masks ({results['segmenter']}) on {results['episodes_file']}", "",
             "| variant | SR | SPL | FPR | FNR | seeds |", "|---|---|---|---|---|---|"]
    for variant, seeds in results["per_seed"].items():
        cells = [_mean_std([s[m] for s in seeds]) for m, _ in METRICS]
        lines.append(f"| {variant} | " + " | ".join(cells) + f" | {len(seeds)} |")
    lines += ["", "## One-sided unpaired t-tests (H1: the later variant is better)", "", "| pair | metric | p |",
              "|---|---|---|"]
    lines += [f"| {r['pair']} | {r['metric']} | "
              + ("n/a (no variance)" if np.isnan(r["p_value"]) else f"{r['p_value']:.4g}") + " |"
              for r in results["t_tests"]]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def run(args: argparse.Namespace) -> int:
    from ovnav.paths import resolve_policy_path
    from ovnav.perception.calibration import UNCALIBRATED

    for f in (args.train_episodes, args.episodes):
        if not f.exists():
            raise UserError(f"{f}: no such episode file; make it with 'platform episodes generate'")
    if args.workers < 1:
        raise UserError(f"--workers {args.workers}: give 1 or more processes")
    if args.seeds < 1:
        raise UserError(f"--seeds {args.seeds}: need at least 1 (3 for the paper's t-tests)")
    policy = resolve_policy_path(args.policy)
    calibrated = str(args.thresholds) if args.thresholds else None
    args.out.mkdir(parents=True, exist_ok=True)
    per_seed: dict[str, list[dict]] = {}
    for variant in [v for v in VARIANTS if v in args.variants]:
        for seed in range(args.seeds):
            if variant == "uncalibrated":
                scores = evaluate_variant(args, variant, policy, seed, UNCALIBRATED, None)
            elif variant == "calibrated":
                scores = evaluate_variant(args, variant, policy, seed, calibrated, None)
            elif variant == "fine-tuned":
                tuned = finetune(args, policy, seed, lighting=False)
                scores = evaluate_variant(args, variant, tuned, seed, calibrated, None)
            else:
                tuned = finetune(args, policy, seed, lighting=True)
                scores = evaluate_variant(args, variant, tuned, seed, calibrated, LIGHTING_EVAL_SEED + seed)
            per_seed.setdefault(variant, []).append(scores)
    results = {"segmenter": args.segmenter, "policy": str(policy), "episodes_file": str(args.episodes),
               "eval_n": args.eval_n, "seeds": args.seeds, "finetune_steps": args.finetune_steps,
               "finetune_lr": args.finetune_lr, "finetune_algo": args.finetune_algo, "per_seed": per_seed,
               "t_tests": t_tests(per_seed)}
    write_text_atomic(args.out / "results.json", to_json(results) + "\n")
    write_table(results, args.out / "table.md")
    emit(results, args.json, (args.out / "table.md").read_text(encoding="utf-8"))
    return 0
