"""Profiling reports: ``report.json`` (every number), ``report.md`` (tables) and PNG plots.

The JSON layout is versioned (``schema_version``); ``validate`` checks it and ``compare`` diffs
two reports. Every timing carries the machine and software versions it was measured with.
"""

import json
import os
import platform as stdlib_platform
from pathlib import Path

import numpy as np

from ovnav.atomic_io import write_bytes_atomic
from ovnav.console import read_json_file
from ovnav.errors import UserError

SCHEMA_VERSION = 1
REQUIRED_KEYS = ("schema_version", "machine", "config", "latency_ms", "memory", "flops", "projection", "paper_table_j")
STAT_KEYS = ("mean_ms", "std_ms", "p50_ms", "p95_ms", "p99_ms", "repeats")


def machine_info(device: str) -> dict:
    """The machine and software versions a measurement ran on."""
    import mujoco
    import torch

    info = {
        "python": stdlib_platform.python_version(),
        "os": f"{stdlib_platform.system()} {stdlib_platform.release()}",
        "cpu": stdlib_platform.processor() or stdlib_platform.machine(),
        "cpu_count": os.cpu_count(),
        "torch": torch.__version__,
        "torch_threads": torch.get_num_threads(),
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
    }
    try:
        import onnxruntime

        info["onnxruntime"] = onnxruntime.__version__
    except ImportError:
        info["onnxruntime"] = None
    if device.startswith("cuda"):
        info["gpu"] = torch.cuda.get_device_name(device)
        info["cuda"] = torch.version.cuda
    return info


def validate(report: dict) -> None:
    """Raise ``UserError`` naming the first missing or malformed field of a report."""
    for key in REQUIRED_KEYS:
        if key not in report:
            raise UserError(f"profile report lacks the field {key!r}; regenerate it with 'platform profile'")
    if report["schema_version"] != SCHEMA_VERSION:
        raise UserError(f"profile report has schema_version {report['schema_version']}, this version reads {SCHEMA_VERSION}")
    for name, stats in {"step": report["latency_ms"]["step"], **report["latency_ms"]["components"]}.items():
        missing = [k for k in STAT_KEYS if k not in stats]
        if missing:
            raise UserError(f"profile report: latency of {name!r} lacks {', '.join(missing)}")


def load(path: str | Path) -> dict:
    """Read and validate a ``report.json``."""
    report = read_json_file(path, "no such profile report; create one with 'platform profile --out DIR'")
    validate(report)
    return report


def _markdown(report: dict) -> str:
    cfg, mem = report["config"], report["memory"]
    lines = [
        f"# Policy step profile: {cfg['policy']} ({cfg['seg']} masks, {cfg['device']}, {cfg['dtype']})",
        "",
        f"Machine: {report['machine'].get('gpu') or report['machine']['cpu']}, "
        f"{report['machine']['cpu_count']} cores, torch {report['machine']['torch']} "
        f"({report['machine']['torch_threads']} threads).",
        "",
        "## Latency per step (measured)",
        "",
        "| component | mean ms | std | p50 | p95 | p99 | GFLOPs |",
        "|---|---|---|---|---|---|---|",
    ]
    rows = {**report["latency_ms"]["components"], "whole step": report["latency_ms"]["step"]}
    for name, s in rows.items():
        gflops = report["flops"].get(name if name != "whole step" else "step", 0) / 1e9
        lines.append(
            f"| {name} | {s['mean_ms']:.2f} | {s['std_ms']:.2f} | {s['p50_ms']:.2f} | {s['p95_ms']:.2f} | {s['p99_ms']:.2f} | {gflops:.3f} |"
        )
    lines += ["", "## Memory", "", "| what | MiB |", "|---|---|"]
    for key, value in mem.items():
        if key.endswith("_bytes") and value is not None:
            lines.append(f"| {key[:-6].replace('_', ' ')} | {value / 2**20:.1f} |")
    lines += ["", "## Jetson projection (a roofline estimate from counted FLOPs and bytes, not a measurement)", ""]
    lines += ["| target | fits | projected ms/step | bound components |", "|---|---|---|---|"]
    for name, p in report["projection"].items():
        bounds = ", ".join(f"{c}: {v['bound']}" for c, v in p["components"].items())
        lines.append(f"| {name} | {'yes' if p['fits'] else 'NO'} | {p['total_ms']:.1f} | {bounds} |")
    table_j = report["paper_table_j"]
    lines += [
        "",
        f"Paper ({table_j['source']}): GT masks {table_j['gt']['h100_ms'][0]} ms on an H100 and "
        f"{table_j['gt']['jetson_orin_ms'][0]} ms on a Jetson Orin; YOLOE masks {table_j['yoloe']['h100_ms'][0]} / "
        f"{table_j['yoloe']['jetson_orin_ms'][0]} ms; GPU memory {table_j['gt']['gpu_memory_mb']} / {table_j['yoloe']['gpu_memory_mb']} MB.",
    ]
    if report.get("onnx"):
        o = report["onnx"]
        lines += ["", "## ONNX (onnxruntime, CPU)", "", f"Step graph: {o['latency']['mean_ms']:.2f} ms mean, max |diff| vs PyTorch {o['max_abs_diff']:.2e}."]
    return "\n".join(lines) + "\n"


def _plots(report: dict, samples_ms: np.ndarray | None, out_dir: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    comps = report["latency_ms"]["components"]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    names = list(comps)
    ax.barh(names, [comps[n]["mean_ms"] for n in names], xerr=[comps[n]["std_ms"] for n in names], color="tab:blue")
    ax.set_xlabel("ms per step (mean +- std)")
    ax.set_title("Latency breakdown")
    fig.tight_layout()
    paths.append(out_dir / "latency_breakdown.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    if samples_ms is not None:
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.hist(samples_ms, bins=40, color="tab:green")
        for q in ("p50_ms", "p95_ms", "p99_ms"):
            ax.axvline(report["latency_ms"]["step"][q], linestyle="--", color="k", linewidth=0.8)
        ax.set_xlabel("whole-step latency (ms); dashed: p50, p95, p99")
        ax.set_ylabel("steps")
        ax.set_title("Latency distribution")
        fig.tight_layout()
        paths.append(out_dir / "latency_distribution.png")
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
    return paths


def write(report: dict, out_dir: str | Path, step_samples_ms: np.ndarray | None = None) -> list[Path]:
    """Validate ``report`` and write report.json, report.md and the plots into ``out_dir``."""
    validate(report)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_bytes_atomic(out_dir / "report.json", json.dumps(report, indent=2).encode())
    write_bytes_atomic(out_dir / "report.md", _markdown(report).encode())
    return [out_dir / "report.json", out_dir / "report.md", *_plots(report, step_samples_ms, out_dir)]


def compare(a: dict, b: dict) -> str:
    """A table of the latency and memory of two reports side by side, with the ratio b / a."""
    rows = [("whole step", a["latency_ms"]["step"]["mean_ms"], b["latency_ms"]["step"]["mean_ms"], "ms")]
    for name in a["latency_ms"]["components"]:
        if name in b["latency_ms"]["components"]:
            rows.append((name, a["latency_ms"]["components"][name]["mean_ms"], b["latency_ms"]["components"][name]["mean_ms"], "ms"))
    for key in ("parameters_bytes", "cache_bytes", "peak_rss_bytes", "max_allocated_bytes"):
        if a["memory"].get(key) is not None and b["memory"].get(key) is not None:
            rows.append((key[:-6].replace("_", " "), a["memory"][key] / 2**20, b["memory"][key] / 2**20, "MiB"))
    lines = [f"{'':<22} {'A':>10} {'B':>10} {'B/A':>7}", f"{'-' * 22} {'-' * 10} {'-' * 10} {'-' * 7}"]
    for name, va, vb, unit in rows:
        ratio = vb / va if va else float("nan")
        lines.append(f"{name + ' (' + unit + ')':<22} {va:>10.2f} {vb:>10.2f} {ratio:>7.2f}")
    return "\n".join(lines)
