"""Counted FLOPs of the policy's transformer equal the analytic count; the profile end to end."""

import json
import subprocess
import sys

import torch

from ovnav.policy.model import build_policy
from ovnav.profiling.flops import TransformerShape, count_flops, count_kernels, decoder_flops, linear_flops


def _shape(policy) -> TransformerShape:
    cfg = policy.cfg
    return TransformerShape(cfg.n_layers, cfg.d_model, cfg.n_heads, cfg.mlp_hidden)


def test_cached_step_flops_equal_the_analytic_count():
    policy = build_policy("cpu-small").eval()
    k, v, valid = policy.empty_kv_cache(1)
    token = torch.randn(1, policy.cfg.d_model)
    counted = count_flops(lambda: policy.transformer.step(token, torch.tensor([7]), k, v, valid))
    assert counted == decoder_flops(_shape(policy), n_new=1, n_keys=policy.cfg.context)


def test_full_window_flops_equal_the_analytic_count():
    policy = build_policy("tiny").eval()
    t = policy.cfg.context
    x = torch.randn(1, t, policy.cfg.d_model)
    positions = torch.arange(t)[None]
    allowed = torch.ones(1, t, t, dtype=torch.bool).tril()
    counted = count_flops(lambda: policy.transformer(x, positions, allowed))
    assert counted == decoder_flops(_shape(policy), n_new=t, n_keys=t)


def test_heads_flops_and_kernel_count():
    policy = build_policy("tiny").eval()
    h = torch.randn(1, policy.cfg.d_model)
    assert count_flops(lambda: policy.actor(h)) == linear_flops(policy.cfg.d_model, policy.cfg.n_actions)
    assert count_kernels(lambda: policy.actor(h)) == 1


def test_profile_command_writes_a_valid_report(tmp_path):
    cmd = [sys.executable, "-m", "ovnav", "profile", "--policy", "tiny", "--repeats", "3", "--warmup", "1",
           "--threads", "1", "--target", "orin-nano-8gb", "--cache", "kv", "--out", str(tmp_path)]
    subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=240)
    report = json.loads((tmp_path / "report.json").read_text())
    assert set(report["latency_ms"]["components"]) == {"segmenter", "image_encoder", "mask_encoder", "fusion", "transformer", "heads"}
    assert report["config"]["threads"] == 1
    assert report["onnx"]["max_abs_diff"] <= 1e-4
    proj = report["projection"]["orin-nano-8gb"]
    assert proj["fits"] and proj["total_ms"] > 0 and "projection" in proj["kind"]
    assert report["memory"]["cache_bytes"] == 2 * 2 * 100 * 32 * 4  # layers x (k, v) x window x d_model x fp32
    assert (tmp_path / "report.md").read_text().startswith("# Policy step profile")
    assert (tmp_path / "latency_breakdown.png").stat().st_size > 1000


def test_window_cache_step_matches_the_policy_runner():
    from ovnav.policy.inference import PolicyRunner
    from ovnav.profiling.step_model import StepModel, load_image_encoder
    from ovnav.profiling.profiler import synthetic_inputs

    policy = build_policy("tiny").eval()
    encoder, _ = load_image_encoder(policy.cfg.image_encoder, None)
    step = StepModel(policy, encoder, "gt", None, "cpu", torch.float32, "window")
    runner = PolicyRunner(policy, 1)
    x = synthetic_inputs("ovon", policy.cfg.text_dim)
    for _ in range(3):
        mask = step.mask_tensor(step.goal_mask(x))
        features = step.image_features(x)
        ours = step.transformer(step.token(features, x.text_embedding, step.mask_feature(mask)))
        step.step_index += 1
        theirs, _ = runner.act(features, x.text_embedding, torch.zeros(1, dtype=torch.long), mask)
        assert torch.allclose(ours, theirs, atol=1e-5)


def test_profile_loads_the_shipped_policy_by_name_and_its_step_matches_the_policy_runner():
    """The shipped policy has the goal-depth, free-space and quadrant-image inputs; the profiled step must compute
    what the deployed runner computes, from the same frame, mask and depth."""
    from ovnav.policy.inference import PolicyRunner
    from ovnav.profiling.profiler import synthetic_inputs
    from ovnav.profiling.step_model import StepModel, load_image_encoder, load_policy

    policy, source = load_policy("ovsegdt")
    cfg = policy.cfg
    assert source.startswith("checkpoint") and cfg.image_regions and cfg.goal_depth_input and cfg.free_space_input
    policy = policy.eval()
    encoder, _ = load_image_encoder(policy.cfg.image_encoder, None, policy.cfg.image_px, policy.cfg.image_regions)
    step = StepModel(policy, encoder, "gt", None, "cpu", torch.float32, "window")
    runner = PolicyRunner(policy, 1)
    x = synthetic_inputs("ovon", policy.cfg.text_dim)
    for _ in range(3):
        goal_mask = step.goal_mask(x)
        mask = step.mask_tensor(goal_mask)
        features = step.image_features(x)
        depth, free = step.goal_depth(x, goal_mask), step.free_space(x)
        ours = step.transformer(step.token(features, x.text_embedding, step.mask_feature(mask), depth, free))
        step.step_index += 1
        theirs, _ = runner.act(features, x.text_embedding, torch.zeros(1, dtype=torch.long), mask, goal_depth_m=depth,
                               free_space_m=free)
        assert torch.allclose(ours, theirs, atol=1e-5)
