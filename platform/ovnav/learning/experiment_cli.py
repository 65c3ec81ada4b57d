"""Run the paper's comparisons: EALM against the baselines over seeds, with t-tests and the observation
ablation (``ealm-vs-baselines``), and navigation on predicted masks (``predicted-masks``, appendix Table H;
``ovnav.perception.robustness_experiment``).

    platform experiment ealm-vs-baselines --train-episodes train.json.gz \\
        --eval-episodes val_seen.json.gz val_unseen.json.gz --seeds 3 --steps 200000 --envs 4 --out exp/

For each algorithm and seed it trains a run (``platform train`` in a subprocess; an interrupted
experiment resumes its runs), evaluates the greedy policy on every eval file, and writes
``results.json`` and ``table.md``: SR, SPL and collisions as mean +- std over seeds, one-sided
unpaired t-tests (scipy) between the chosen pairs ("A>B": A has higher SR/SPL, fewer collisions),
and the observation ablation of appendix Table G (mask + text, mask only, text only) for EALM on the
last eval file. The baselines' switch points scale with --steps as in the paper (EarlySwitcher
40M..60M of 200M; DagRL switches at 40M).
"""

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np

from ovnav.console import emit, to_json
from ovnav.errors import UserError
from ovnav.learning.config import ALGOS, HelpFormatter
from ovnav.nav.paired_tests import unpaired_t

DEFAULT_PAIRS = ("dagger-ppo>dagger", "early-switch>dagger-ppo", "ealm>dagrl", "ealm>ppo")
ABLATIONS = ("mask+text", "mask", "text")
METRICS = (("sr", "greater"), ("spl", "greater"), ("collisions", "less"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = HelpFormatter
    sub = parser.add_subparsers(dest="experiment", required=True)
    p = sub.add_parser("ealm-vs-baselines", help="EALM vs PPO, DAgger, DAgger+PPO, EarlySwitcher, DagRL",
                       formatter_class=HelpFormatter)
    p.add_argument("--train-episodes", type=Path, required=True, help="training episode file")
    p.add_argument("--eval-episodes", type=Path, nargs="+", required=True,
                   help="evaluation episode files (e.g. val_seen, val_seen_synonyms, val_unseen); the last one "
                        "is used for the observation ablation")
    p.add_argument("--algos", nargs="+", choices=ALGOS, default=list(ALGOS))
    p.add_argument("--seeds", type=int, default=3, help="seeds per algorithm (paper: 3)")
    p.add_argument("--steps", type=int, default=200_000, help="env steps per run")
    p.add_argument("--envs", type=int, default=4, help="envs per run")
    p.add_argument("--config", default="cpu-small", help="policy preset")
    p.add_argument("--eval-n", type=int, default=50, help="episodes per eval file (the first N)")
    p.add_argument("--max-steps", type=int, default=500, help="eval episode step cap (the benchmark's is 500)")
    p.add_argument("--pairs", nargs="+", default=list(DEFAULT_PAIRS), help="t-test pairs 'A>B'")
    p.add_argument("--image-size", default=None, metavar="WxH", help="render size for training and eval")
    p.add_argument("--no-ablation", action="store_true", help="skip the observation ablation")
    p.add_argument("--train-arg", action="append", default=[],
                   help="extra option passed to every 'platform train' (repeat; e.g. --train-arg=--in-process)")
    p.add_argument("--out", type=Path, required=True, help="experiment folder")
    p.add_argument("--json", action="store_true", help="print results.json instead of the table")
    from ovnav.perception import robustness_experiment

    robustness_experiment.add_arguments(sub.add_parser(
        "predicted-masks", formatter_class=HelpFormatter,
        help="Table H analog: SR, FPR, FNR on predicted masks (uncalibrated, calibrated, fine-tuned, + lighting)",
        description=robustness_experiment.__doc__))


def _switch_args(algo: str, steps: int) -> list[str]:
    if algo == "early-switch":
        start = int(0.2 * steps)
        return ["--switch-start-steps", str(start), "--switch-end-steps", str(max(int(0.3 * steps), 1 + start))]
    if algo == "dagrl":
        return ["--dagrl-switch-steps", str(int(0.2 * steps))]
    return []


def run_training(train_args: list[str], run_dir: Path, what: str) -> Path:
    """``platform train TRAIN_ARGS --out RUN_DIR`` in a subprocess, resumed when RUN_DIR holds a
    checkpoint and skipped when it holds a finished policy; returns RUN_DIR."""
    if (run_dir / "policy").is_dir():
        return run_dir
    cmd = [sys.executable, "-m", "ovnav", "train", *train_args, "--out", str(run_dir), "--no-progress"]
    if (run_dir / "checkpoint.pt").exists():
        cmd.append("--resume")
    if subprocess.run(cmd).returncode != 0:
        raise UserError(f"training {what} failed; see the output above (command: {' '.join(cmd)})")
    return run_dir


def train_run(args: argparse.Namespace, algo: str, seed: int) -> Path:
    """Train (or finish) one run; returns its directory."""
    train_args = ["--algo", algo, "--config", args.config, "--seed", str(seed), "--steps", str(args.steps),
                  "--envs", str(args.envs), "--episodes", str(args.train_episodes),
                  *_switch_args(algo, args.steps), *args.train_arg]
    if args.image_size:
        train_args += ["--image-size", args.image_size]
    return run_training(train_args, args.out / "runs" / f"{algo}-s{seed}", f"{algo} seed {seed}")


class AblatedObservation:
    """A navigation policy that sees the mask, the text goal, or both (Table G: the other is zeroed)."""

    def __init__(self, policy, mode: str):
        self.policy, self.mode = policy, mode

    def reset(self, seed: int) -> None:
        self.policy.reset(seed)

    def act(self, obs: dict, env) -> int:
        if self.mode == "mask":
            obs = {**obs, "goal_embedding": np.zeros_like(obs["goal_embedding"])}
        elif self.mode == "text":
            obs = {**obs, "goal_mask": np.zeros_like(obs["goal_mask"])}
        return self.policy.act(obs, env)


def evaluate_policy(policy_dir: Path, episodes_file: Path, n: int, image_size, mode: str = "mask+text",
                    max_steps: int = 500) -> dict:
    """Greedy SR, SPL and mean collisions of a policy on the first ``n`` episodes of a file."""
    from ovnav.nav.env import EnvConfig, ObjectNavEnv
    from ovnav.nav.episodes import load
    from ovnav.nav.evaluate import run_episode
    from ovnav.policy.checkpoint import load_navigation_policy

    episodes = sorted(load(episodes_file)[:n], key=lambda e: e.scene)
    policy = AblatedObservation(load_navigation_policy(policy_dir, seed=0), mode)
    config = EnvConfig(episodes=str(episodes_file), text_encoder=policy.policy.config.text_encoder,
                       image_size_px=image_size, max_steps=max_steps)
    env = ObjectNavEnv(config, episodes=episodes)
    try:
        results = [run_episode(env, policy, e, seed=0, index=i) for i, e in enumerate(episodes)]
    finally:
        env.close()
    return {"sr": float(np.mean([r.success for r in results])), "spl": float(np.mean([r.spl for r in results])),
            "collisions": float(np.mean([r.collisions for r in results])), "episodes": len(results)}


def t_tests(per_seed: dict, pairs: list[str], splits: list[str]) -> list[dict]:
    """One-sided unpaired t-tests (H1: A better than B) per metric and split."""
    rows = []
    for pair in pairs:
        if ">" not in pair:
            raise UserError(f"--pairs {pair!r}: write pairs as A>B, e.g. ealm>dagrl")
        a, b = pair.split(">", 1)
        if a not in per_seed or b not in per_seed:
            continue
        for split in splits:
            for metric, side in METRICS:
                xa = [s[split][metric] for s in per_seed[a]]
                xb = [s[split][metric] for s in per_seed[b]]
                if len(xa) < 2 or len(xb) < 2:
                    continue
                p = unpaired_t(xa, xb, side)
                rows.append({"pair": pair, "split": split, "metric": metric, "alternative": side, "p_value": p,
                             "significant_0.05": bool(p < 0.05)})
    return rows


def _mean_std(values: list[float]) -> str:
    return f"{np.mean(values):.3f} +- {np.std(values, ddof=1) if len(values) > 1 else 0.0:.3f}"


def write_table(results: dict, path: Path) -> None:
    lines = ["# EALM vs baselines", "", "| algorithm | split | SR | SPL | collisions |", "|---|---|---|---|---|"]
    for algo, seeds in results["per_seed"].items():
        for split in results["splits"]:
            cells = [_mean_std([s[split][m] for s in seeds]) for m, _ in METRICS]
            lines.append(f"| {algo} | {split} | " + " | ".join(cells) + " |")
    lines += ["", "## One-sided unpaired t-tests (H1: A better than B)", "", "| pair | split | metric | p |",
              "|---|---|---|---|"]
    lines += [f"| {r['pair']} | {r['split']} | {r['metric']} | "
              + ("n/a (no variance)" if np.isnan(r["p_value"]) else f"{r['p_value']:.4g}") + " |"
              for r in results["t_tests"]]
    if results.get("ablation"):
        lines += ["", f"## Observation ablation (EALM, {results['ablation_split']})", "",
                  "| observation | SR | SPL | collisions |", "|---|---|---|---|"]
        for mode, seeds in results["ablation"].items():
            lines.append(f"| {mode} | " + " | ".join(_mean_std([s[m] for s in seeds]) for m, _ in METRICS) + " |")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def run(args: argparse.Namespace) -> int:
    if args.experiment == "predicted-masks":
        from ovnav.perception import robustness_experiment

        return robustness_experiment.run(args)
    from ovnav.sim.camera import parse_image_size

    for f in [args.train_episodes, *args.eval_episodes]:
        if not f.exists():
            raise UserError(f"{f}: no such episode file; make it with 'platform episodes generate'")
    if args.seeds < 1:
        raise UserError(f"--seeds {args.seeds}: need at least 1 (3 for the paper's t-tests)")
    image_size = parse_image_size(args.image_size)
    args.out.mkdir(parents=True, exist_ok=True)
    splits = [f.name.split(".")[0] for f in args.eval_episodes]
    per_seed: dict[str, list[dict]] = {}
    ablation: dict[str, list[dict]] = {m: [] for m in ABLATIONS}
    for algo in args.algos:
        for seed in range(args.seeds):
            run_dir = train_run(args, algo, seed)
            scores = {split: evaluate_policy(run_dir / "policy", f, args.eval_n, image_size, max_steps=args.max_steps)
                      for split, f in zip(splits, args.eval_episodes)}
            per_seed.setdefault(algo, []).append(scores)
            if algo == "ealm" and not args.no_ablation:
                for mode in ABLATIONS:
                    ablation[mode].append(scores[splits[-1]] if mode == "mask+text" else evaluate_policy(
                        run_dir / "policy", args.eval_episodes[-1], args.eval_n, image_size, mode, args.max_steps))
    results = {"splits": splits, "per_seed": per_seed, "t_tests": t_tests(per_seed, args.pairs, splits),
               "ablation": {m: v for m, v in ablation.items() if v}, "ablation_split": splits[-1],
               "steps": args.steps, "envs": args.envs, "seeds": args.seeds, "config": args.config}
    (args.out / "results.json").write_text(to_json(results) + "\n", encoding="utf-8")
    write_table(results, args.out / "table.md")
    emit(results, args.json, (args.out / "table.md").read_text(encoding="utf-8"))
    return 0
