"""``profile_policy``: measure a policy step component by component and build the report dict.

What is measured here (on this machine, this device): latency of every component and of the whole
step, FLOPs (counted), parameter / activation / KV-cache bytes, process peak RSS or CUDA peaks.
What is projected (marked as such): latency and fit on Jetson Orin targets (``roofline``).
"""

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from ovnav.profiling import devices, memory, report, roofline
from ovnav.profiling.flops import count_flops, count_kernels
from ovnav.profiling.step_model import DTYPES, StepInputs, StepModel, load_image_encoder, load_policy
from ovnav.profiling.timing import measure
from ovnav.scenes.vocabulary import by_key, category_id
from ovnav.sim.camera import profile as camera_profile

GOAL = "chair"


@dataclass(frozen=True)
class ProfileRequest:
    policy: str = "cpu-small"
    seg: str = "gt"
    device: str = "cpu"
    dtype: str = "fp32"
    threads: int | None = None
    targets: tuple[str, ...] = tuple(devices.TARGETS)
    camera: str = "ovon"
    repeats: int = 100
    warmup: int = 10
    image_weights: str | None = None
    onnx: bool = True
    cache: str = "window"


def synthetic_inputs(camera: str, text_dim: int, seed: int = 0) -> StepInputs:
    """A frame at the camera's resolution with the goal covering a central rectangle, and a depth image
    uniform in [0.5, 5) m."""
    cam = camera_profile(camera)
    rng = np.random.default_rng(seed)
    rgb = rng.integers(0, 256, (cam.height_px, cam.width_px, 3), dtype=np.uint8)
    ids = np.zeros((cam.height_px, cam.width_px), np.int32)
    ids[cam.height_px // 3 : cam.height_px // 2, cam.width_px // 4 : cam.width_px // 2] = category_id(by_key(GOAL))
    text = torch.nn.functional.normalize(torch.from_numpy(rng.standard_normal((1, text_dim)).astype(np.float32)), dim=-1)
    depth = rng.uniform(0.5, 5.0, (cam.height_px, cam.width_px)).astype(np.float32)
    return StepInputs(rgb, ids, GOAL, text, depth)


def _segmenter(seg: str):
    if seg == "gt":
        return None
    from ovnav.perception.segmenter import build_segmenter

    return build_segmenter(seg)


def activation_bytes(module: torch.nn.Module, fn) -> int:
    """Bytes written by the leaf modules of ``module`` during one call of ``fn``."""
    total = [0]

    def hook(_m, _inputs, output):
        for t in output if isinstance(output, (tuple, list)) else (output,):
            if isinstance(t, torch.Tensor):
                total[0] += t.numel() * t.element_size()

    handles = [m.register_forward_hook(hook) for m in module.modules() if not list(m.children())]
    try:
        fn()
    finally:
        for h in handles:
            h.remove()
    return total[0]


def _element_bytes(dtype: str) -> int:
    return torch.empty((), dtype=DTYPES[dtype]).element_size()


def _onnx_section(step: StepModel, repeats: int) -> dict:
    """Export the policy's step graph, check it against PyTorch and time it in onnxruntime."""
    import onnxruntime as ort

    from ovnav.policy.export import check_onnx, example_inputs, export_onnx, input_names

    policy = step.policy.to("cpu").float()
    with tempfile.TemporaryDirectory() as tmp:
        path = export_onnx(policy, Path(tmp) / "step.onnx")
        diff = check_onnx(policy, path, n_envs=1)
        session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        inputs = example_inputs(policy, 1, steps_done=policy.cfg.context)
        feeds = dict(zip(input_names(policy), (x.numpy() for x in inputs)))
        stats, _ = measure(lambda: session.run(None, feeds), repeats=repeats, warmup=5)
    step.policy.to(step.device)
    return {"graph": "OVSegDT.step (token window cache), batch 1", "max_abs_diff": diff, "latency": stats.as_dict(),
            "provider": "CPUExecutionProvider"}


def profile_policy(req: ProfileRequest) -> tuple[dict, np.ndarray]:
    """Measure ``req`` and return the report dict and the whole-step latency samples (ms)."""
    if req.threads:
        torch.set_num_threads(req.threads)
    torch.manual_seed(0)
    policy, policy_source = load_policy(req.policy)
    encoder, encoder_weights = load_image_encoder(policy.cfg.image_encoder, req.image_weights, policy.cfg.image_px,
                                                  policy.cfg.image_regions)
    step = StepModel(policy, encoder, req.seg, _segmenter(req.seg), req.device, DTYPES[req.dtype], req.cache)
    x = synthetic_inputs(req.camera, policy.cfg.text_dim)
    text = x.text_embedding.to(req.device)
    if req.device.startswith("cuda"):
        torch.cuda.reset_peak_memory_stats(req.device)

    goal_mask = step.goal_mask(x)
    mask = step.mask_tensor(goal_mask)
    features = step.image_features(x)
    mask_feature = step.mask_feature(mask)
    goal_depth, free_space, pose = step.goal_depth(x, goal_mask), step.free_space(x), step.pose(x)
    token = step.token(features, text, mask_feature, goal_depth, free_space, pose)
    hidden = torch.zeros(1, policy.cfg.d_model, device=req.device)
    components = {
        "segmenter": (lambda: step.goal_mask(x), getattr(step.segmenter, "network", None)),
        "image_encoder": (lambda: step.image_features(x), encoder.network),
        "mask_encoder": (lambda: step.mask_feature(step.mask_tensor(goal_mask)), policy.goal_mask_encoder),
        "fusion": (lambda: step.token(features, text, mask_feature, goal_depth, free_space, pose), policy.fusion),
        "transformer": (lambda: step.transformer(token), policy.transformer),
        "heads": (lambda: step.heads(hidden), None),
    }
    latency, flops, costs = {}, {}, {}
    element = _element_bytes(req.dtype)
    if req.cache == "kv":
        cache_bytes = memory.kv_cache_bytes(len(policy.transformer.layers), policy.transformer.n_heads,
                                            policy.transformer.head_dim, policy.cfg.context, 1, DTYPES[req.dtype])
    else:
        cache_bytes = sum(t.numel() * t.element_size() for t in step.cache)
    peak_activation = 0
    for name, (fn, module) in components.items():
        stats, _ = measure(fn, repeats=req.repeats, warmup=req.warmup, device=req.device)
        latency[name] = stats.as_dict()
        flops[name] = count_flops(fn)
        weights = sum(p.numel() for p in module.parameters()) * element if module is not None else 0
        if name == "heads":
            weights = sum(p.numel() for m in (policy.actor, policy.critic) for p in m.parameters()) * element
        acts = activation_bytes(module, fn) if module is not None else 0
        peak_activation = max(peak_activation, acts)
        costs[name] = roofline.ComponentCost(name, flops[name], weights + 2 * acts + (cache_bytes if name == "transformer" else 0),
                                             count_kernels(fn))
    step_stats, samples = measure(lambda: step.step(x), repeats=req.repeats, warmup=req.warmup, device=req.device)
    flops["step"] = sum(flops.values())

    parameters = memory.tensor_bytes(policy) + memory.tensor_bytes(encoder.network)
    if getattr(step.segmenter, "network", None) is not None:
        parameters += memory.tensor_bytes(step.segmenter.network)
    mem = {
        "parameters_bytes": parameters,
        "cache_bytes": cache_bytes,
        "cache_mode": req.cache,
        "activation_bytes": peak_activation,
        "peak_rss_bytes": memory.peak_rss_bytes(),
    }
    if req.device.startswith("cuda"):
        mem.update(memory.cuda_peaks(req.device))

    projection = {}
    for name in req.targets:
        t = devices.target(name)
        per = {c: {"ms": roofline.projected_ms(cost, t, req.dtype), "bound": roofline.bound(cost, t, req.dtype),
                   "kernels": cost.kernels} for c, cost in costs.items()}
        need = parameters + cache_bytes + peak_activation
        projection[name] = {
            "kind": "projection (roofline from counted FLOPs and bytes), not a measurement",
            "target": t.as_dict(),
            "fits": roofline.fits(need, t),
            "memory_needed_bytes": need,
            "total_ms": sum(v["ms"] for v in per.values()),
            "components": per,
        }

    result = {
        "schema_version": report.SCHEMA_VERSION,
        "machine": report.machine_info(req.device),
        "config": {
            "policy": req.policy, "policy_source": policy_source, "image_encoder": policy.cfg.image_encoder,
            "image_encoder_weights": encoder_weights, "seg": req.seg, "device": req.device, "dtype": req.dtype,
            "threads": torch.get_num_threads(), "cache": req.cache, "camera": req.camera, "repeats": req.repeats, "warmup": req.warmup,
            "inputs": "synthetic frame at the camera resolution, goal 'chair' covering a rectangle; batch 1",
        },
        "latency_ms": {"step": step_stats.as_dict(), "components": latency},
        "memory": mem,
        "flops": flops,
        "projection": projection,
        "paper_table_j": devices.PAPER_TABLE_J,
        "onnx": _onnx_section(step, req.repeats) if req.onnx else None,
    }
    return result, samples
