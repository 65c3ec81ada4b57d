"""Policy step latency: the cached step vs recomputing the 100-step window, and their agreement.

Measured in one run, interleaved round-robin so machine load hits every variant alike:

- ``window``: ``OVSegDT.step`` (the default cache: one new token encoded, transformer over the cached
  window, last layer for one query);
- ``kv``: ``OVSegDT.step_kv`` (per-layer KV cache; an approximation once the window slides);
- ``recompute``: ``window_logits``, the chunk forward over the last ``context`` raw steps (every mask
  re-encoded), which is what a policy without a cache must do each step.

All timed at a full window (step index >= context). ``speedup`` = recompute / window. ``max_abs_diff``:
the largest |logit or value difference| of the window cache against the recompute over an episode
that runs past the window's slide (``kv_max_abs_diff`` likewise for the KV cache).

``--encoders`` also times the frozen image encoders per frame at 224 px (batch 1) plus the
alternative that was measured against them: a small CNN trained end to end (never cached: it runs
forward *and* backward in every training pass).
"""

import argparse
import time

import torch
from torch import nn

from ovnav.console import emit
from ovnav.errors import UserError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", default="cpu-small", help="policy preset (random weights)")
    parser.add_argument("--threads", type=int, default=2, help="torch CPU threads")
    parser.add_argument("--device", default="cpu", help="torch device (cpu, cuda)")
    parser.add_argument("--envs", type=int, default=1, help="environments stepped together")
    parser.add_argument("--repeats", type=int, default=20, help="timed steps per variant")
    parser.add_argument("--diff-steps", type=int, default=150, help="episode length of the agreement check")
    parser.add_argument("--diff-every", type=int, default=3, help="compare with the recompute every N steps")
    parser.add_argument("--encoders", action="store_true", help="also time the image encoders")
    parser.add_argument("--json", action="store_true", help="print JSON")


def _episode(model, n: int, t: int, device: torch.device):
    cfg = model.cfg
    g = torch.Generator().manual_seed(0)
    return [x.to(device) for x in (
        torch.randn(n, t, cfg.image_feature_dim, generator=g),
        nn.functional.normalize(torch.randn(n, cfg.text_dim, generator=g), dim=-1),
        torch.randint(1, cfg.n_actions + 1, (n, t), generator=g),
        (torch.rand(n, t, cfg.mask_px, cfg.mask_px, generator=g) > 0.8).to(torch.uint8),
    )]


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize()


def _agreement(model, episode, steps: int, every: int) -> dict:
    from ovnav.policy.inference import PolicyRunner, window_logits

    image, text, prev, mask = episode
    runners = {mode: PolicyRunner(model, image.shape[0], image.device, mode) for mode in ("window", "kv")}
    worst = {"window": 0.0, "kv": 0.0}
    for t in range(steps):
        outs = {mode: r.act(image[:, t], text, prev[:, t], mask[:, t]) for mode, r in runners.items()}
        if t % every and t != steps - 1:
            continue
        ref_logits, ref_values = window_logits(model, image, text, prev, mask, t)
        for mode, (logits, values) in outs.items():
            diff = max(float((logits - ref_logits).abs().max()), float((values - ref_values).abs().max()))
            worst[mode] = max(worst[mode], diff)
    return worst


def _latency(model, episode, repeats: int) -> dict:
    from ovnav.policy.inference import PolicyRunner, window_logits

    image, text, prev, mask = episode
    n, t_last = image.shape[0], image.shape[1] - 1
    device = image.device
    runners = {mode: PolicyRunner(model, n, device, mode) for mode in ("window", "kv")}
    for r in runners.values():  # fill the window
        for t in range(t_last):
            r.act(image[:, t], text, prev[:, t], mask[:, t])

    def cached(mode):
        r = runners[mode]
        r.step_index = torch.full((n,), t_last, dtype=torch.long, device=device)
        r.act(image[:, t_last], text, prev[:, t_last], mask[:, t_last])

    variants = {"window": lambda: cached("window"), "kv": lambda: cached("kv"),
                "recompute": lambda: window_logits(model, image, text, prev, mask, t_last)}
    times = {name: [] for name in variants}
    for name, f in variants.items():  # warm-up
        f()
    for _ in range(repeats):
        for name, f in variants.items():
            _sync(device)
            start = time.perf_counter()
            f()
            _sync(device)
            times[name].append(time.perf_counter() - start)
    return {name: 1e3 * sorted(v)[len(v) // 2] for name, v in times.items()}


class SmallCNN(nn.Module):
    """The end-to-end alternative: a 3-conv + linear encoder (8x8/4, 4x4/2, 3x3/1; 32-64-64 -> 512)."""

    def __init__(self, out_dim: int = 512) -> None:
        super().__init__()
        self.net = nn.Sequential(nn.Conv2d(3, 32, 8, 4), nn.ReLU(), nn.Conv2d(32, 64, 4, 2), nn.ReLU(),
                                 nn.Conv2d(64, 64, 3, 1), nn.ReLU(), nn.Flatten(), nn.Linear(64 * 24 * 24, out_dim))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


def _encoders(repeats: int, device: torch.device) -> dict:
    from ovnav.policy.efficientnet_lite import load_pretrained
    from ovnav.policy.siglip_vit import SiglipVisionTower

    nets = {"efficientnet-lite0": (load_pretrained(), 224), "siglip-b16-256 (random weights)": (SiglipVisionTower(), 256),
            "small-cnn (end to end)": (SmallCNN(), 224)}
    out = {}
    for name, (net, px) in nets.items():
        net = net.to(device).eval()
        x = torch.rand(1, 3, px, px, device=device)
        with torch.no_grad():
            net(x)
            times = []
            for _ in range(repeats):
                _sync(device)
                start = time.perf_counter()
                net(x)
                _sync(device)
                times.append(time.perf_counter() - start)
        params = sum(p.numel() for n, p in net.named_parameters() if not n.startswith("_fc"))
        out[name] = {"ms_per_frame": 1e3 * sorted(times)[len(times) // 2], "params": params, "input_px": px}
    cnn, x = out["small-cnn (end to end)"], torch.rand(8, 3, 224, 224, device=device)
    net = nets["small-cnn (end to end)"][0]
    start = time.perf_counter()
    net(x).sum().backward()
    _sync(device)
    cnn["ms_per_frame_forward_backward_batch8"] = 1e3 * (time.perf_counter() - start) / 8
    return out


def run(args: argparse.Namespace) -> int:
    from ovnav.policy.model import build_policy

    if args.envs < 1 or args.repeats < 1 or args.diff_every < 1:
        raise UserError("--envs, --repeats and --diff-every must be >= 1")
    torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    torch.manual_seed(0)
    model = build_policy(args.config).to(device).eval()
    context = model.cfg.context
    if args.diff_steps <= context:
        raise UserError(f"--diff-steps must exceed the context ({context}) to cross the window's slide")
    with torch.no_grad():
        worst = _agreement(model, _episode(model, args.envs, args.diff_steps, device), args.diff_steps,
                           args.diff_every)
        ms = _latency(model, _episode(model, args.envs, context + 1, device), args.repeats)
    report = {
        "config": args.config, "device": str(device), "threads": args.threads, "envs": args.envs,
        "ms_per_step": ms, "speedup": ms["recompute"] / ms["window"], "speedup_kv": ms["recompute"] / ms["kv"],
        "max_abs_diff": worst["window"], "kv_max_abs_diff": worst["kv"], "diff_steps": args.diff_steps,
        "target_speedup": 4.0, "tolerance": 1e-4,
    }
    if args.encoders:
        report["encoders"] = _encoders(args.repeats, device)
    text = (f"{args.config} on {device} ({args.threads} threads, {args.envs} env): per step window "
            f"{ms['window']:.1f} ms, kv {ms['kv']:.1f} ms, recompute {ms['recompute']:.1f} ms; speedup "
            f"{report['speedup']:.1f}x (kv {report['speedup_kv']:.1f}x); max |diff| vs recompute over "
            f"{args.diff_steps} steps: window {worst['window']:.1e}, kv {worst['kv']:.1e}")
    for name, e in report.get("encoders", {}).items():
        text += f"\n  {name:<34} {e['ms_per_frame']:7.1f} ms/frame  {e['params']:>11,} params"
    emit(report, args.json, text)
    return 0
