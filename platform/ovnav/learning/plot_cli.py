"""Plot training runs side by side: the paper's curves (SR, collisions, PPO ratio, entropy, losses) as PNGs.

    platform plot runs/ealm runs/ppo runs/dagger --out figures/

Each figure has one line per run (labelled with the run's algorithm and directory name) against env
steps, read from the runs' ``metrics.csv``; ``--smooth K`` averages over the last K updates.
"""

import argparse
import json
import math
from pathlib import Path

from ovnav.console import emit
from ovnav.errors import UserError
from ovnav.learning.run_log import METRICS_CSV, read_metrics

FIGURES: dict[str, tuple[str, list[tuple[str, str]]]] = {
    "success_rate": ("Train success rate (50-episode window)", [("train/success", "")]),
    "spl": ("Train SPL (50-episode window)", [("train/spl", "")]),
    "collisions": ("Collisions per episode (50-episode window)", [("train/collisions", "")]),
    "ppo_ratio": ("PPO ratio lambda (share of the PPO action loss)", [("lambda", "")]),
    "entropy": ("Policy entropy (nats) and its EMA", [("entropy", ""), ("entropy_ema", " EMA")]),
}
LOSSES = [("loss/ppo_actor", "PPO actor"), ("loss/value", "critic"), ("loss/dagger", "DAgger"), ("loss/seg", "segmentation"),
          ("loss/goal_heading", "goal heading")]
"""The panels of ``losses.png``; one that no run logged (e.g. goal heading, an optional loss) is left out."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ovnav.learning.config import HelpFormatter

    parser.formatter_class = HelpFormatter
    parser.add_argument("runs", nargs="+", type=Path, help="run directories written by 'platform train'")
    parser.add_argument("--out", type=Path, default=Path("figures"), help="folder for the PNGs")
    parser.add_argument("--smooth", type=int, default=1, help="moving average over this many updates")
    parser.add_argument("--json", action="store_true", help="print the written figure paths as JSON")


def _label(run: Path) -> str:
    try:
        algo = json.loads((run / "config.json").read_text(encoding="utf-8"))["train"]["algo"]
    except (OSError, KeyError, json.JSONDecodeError):
        return run.name
    return f"{algo} ({run.name})"


def _smooth(values: list[float], k: int) -> list[float]:
    out, window = [], []
    for v in values:
        window = (window + [v])[-k:]
        finite = [x for x in window if not math.isnan(x)]
        out.append(sum(finite) / len(finite) if finite else float("nan"))
    return out


def draw(runs: list[Path], out_dir: Path, smooth: int = 1) -> list[Path]:
    """Write one PNG per figure comparing ``runs``; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = {}
    for run in runs:
        if not (run / METRICS_CSV).exists():
            raise UserError(f"{run}: no {METRICS_CSV}; pass directories written by 'platform train'")
        data[_label(run)] = read_metrics(run)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, (title, series) in FIGURES.items():
        fig, ax = plt.subplots(figsize=(6, 4))
        for label, m in data.items():
            for key, suffix in series:
                if key in m:
                    ax.plot(m["env_steps"], _smooth(m[key], smooth), label=label + suffix, marker="." if len(m[key]) < 30 else None)
        ax.set(title=title, xlabel="env steps")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        written.append(out_dir / f"{name}.png")
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)
    losses = [(key, title) for key, title in LOSSES if any(key in m for m in data.values())] or LOSSES[:1]
    fig, axes = plt.subplots(1, len(losses), figsize=(4 * len(losses), 3.5), squeeze=False)
    axes = axes[0]
    for ax, (key, title) in zip(axes, losses):
        for label, m in data.items():
            if key in m:
                ax.plot(m["env_steps"], _smooth(m[key], smooth), label=label)
        ax.set(title=f"{title} loss", xlabel="env steps")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    written.append(out_dir / "losses.png")
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)
    return written


def run(args: argparse.Namespace) -> int:
    if args.smooth < 1:
        raise UserError(f"--smooth {args.smooth}: must be at least 1 update")
    written = draw(args.runs, args.out, args.smooth)
    emit({"figures": [str(p) for p in written]}, args.json, "\n".join(str(p) for p in written))
    return 0
