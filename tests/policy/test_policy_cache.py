"""The cached step equals recomputing the last 100 steps with their true position ids (<= 1e-4)."""

import dataclasses

import pytest
import torch

from ovnav.errors import UserError
from ovnav.policy.config import preset
from ovnav.policy.inference import PolicyRunner, window_logits
from ovnav.policy.model import OVSegDT

STEPS = 300


def _model() -> OVSegDT:
    """The tiny preset (context 100, as the paper) with small masks so the reference stays cheap."""
    torch.manual_seed(0)
    return OVSegDT(dataclasses.replace(preset("tiny"), mask_px=32)).eval()


def _episode(model: OVSegDT, n: int, t: int, seed: int):
    cfg = model.cfg
    g = torch.Generator().manual_seed(seed)
    return (torch.randn(n, t, cfg.image_dim, generator=g),
            torch.nn.functional.normalize(torch.randn(n, cfg.text_dim, generator=g), dim=-1),
            torch.randint(1, cfg.n_actions + 1, (n, t), generator=g),
            (torch.rand(n, t, cfg.mask_px, cfg.mask_px, generator=g) > 0.7).to(torch.uint8))


def test_window_cache_matches_recompute_over_300_steps_with_a_reset():
    """Env 0 runs one 300-step episode; env 1 starts a new episode (new goal) at step 120."""
    model = _model()
    image, text, prev, mask = _episode(model, 2, STEPS, seed=1)
    reset_at = 120
    text_b = torch.nn.functional.normalize(torch.randn(1, model.cfg.text_dim), dim=-1)
    runner = PolicyRunner(model, n_envs=2)
    worst = 0.0
    for t in range(STEPS):
        done = torch.tensor([t == 0, t in (0, reset_at)])
        goal = torch.cat([text[:1], text[1:] if t < reset_at else text_b])
        logits, values = runner.act(image[:, t], goal, prev[:, t], mask[:, t], done=done)
        ref0 = window_logits(model, image[:1], text[:1], prev[:1], mask[:1], t)
        start = 0 if t < reset_at else reset_at
        ref1 = window_logits(model, image[1:, start:], goal[1:], prev[1:, start:], mask[1:, start:], t - start)
        for (ref_logits, ref_values), row in ((ref0, 0), (ref1, 1)):
            worst = max(worst, float((logits[row] - ref_logits[0]).abs().max()),
                        float((values[row] - ref_values[0]).abs().max()))
    assert runner.step_index.tolist() == [STEPS, STEPS - reset_at]
    assert worst <= 1e-4


def test_kv_cache_equals_window_until_the_slide():
    model = _model()
    image, text, prev, mask = _episode(model, 1, 110, seed=2)
    window, kv = PolicyRunner(model, 1, mode="window"), PolicyRunner(model, 1, mode="kv")
    diffs = []
    for t in range(110):
        a, _ = window.act(image[:, t], text, prev[:, t], mask[:, t])
        b, _ = kv.act(image[:, t], text, prev[:, t], mask[:, t])
        diffs.append(float((a - b).abs().max()))
    assert max(diffs[:100]) <= 1e-4
    assert max(diffs[100:]) > 1e-6  # deep-layer keys remember steps the window has dropped


def test_batched_envs_are_independent():
    model = _model()
    image, text, prev, mask = _episode(model, 3, 12, seed=3)
    batched = PolicyRunner(model, 3)
    singles = [PolicyRunner(model, 1) for _ in range(3)]
    for t in range(12):
        logits, _ = batched.act(image[:, t], text, prev[:, t], mask[:, t])
        for i, runner in enumerate(singles):
            one, _ = runner.act(image[i:i + 1, t], text[i:i + 1], prev[i:i + 1, t], mask[i:i + 1, t])
            torch.testing.assert_close(logits[i:i + 1], one, atol=1e-5, rtol=1e-5)


def test_unknown_cache_mode():
    with pytest.raises(UserError, match="window, kv"):
        PolicyRunner(_model(), 1, mode="ring")


def test_fast_exact_step_equals_the_window_step_before_and_after_the_slide():
    """``step_exact_fast`` (KV cache while young, window after) returns what ``step`` returns."""
    model = _model()
    image, text, prev, mask = _episode(model, 2, 130, seed=4)
    window = list(model.empty_window(2))
    both = [*model.empty_window(2), *model.empty_kv_cache(2)]
    offset = torch.tensor([0, 40])  # env 1 is 40 steps older: the batch mixes young and slid windows
    worst = 0.0
    with torch.no_grad():
        for t in range(130):
            args = (image[:, t], text, prev[:, t], mask[:, t], offset + t)
            a, va, *window = model.step(*args, *window)
            b, vb, *both = model.step_exact_fast(*args, *both)
            worst = max(worst, float((a - b).abs().max()), float((va - vb).abs().max()))
    assert worst <= 1e-4


def test_a_stop_logit_offset_raises_stop_by_exactly_that_in_every_step_path(tmp_path):
    from ovnav.policy.checkpoint import load_checkpoint, save_checkpoint
    from ovnav.policy.model import with_stop_logit_offset

    model = _model()
    raised = with_stop_logit_offset(model, 1.25).eval()
    assert raised.cfg.stop_logit_offset == 1.25 and "action_logit_offset" not in raised.state_dict()
    image, text, prev, mask = _episode(model, 1, 5, seed=4)
    shift = torch.tensor([1.25, 0.0, 0.0, 0.0])
    reloaded = load_checkpoint(save_checkpoint(tmp_path / "raised", raised)).model
    for mode in ("window", "kv"):
        runners = [PolicyRunner(m, 1, mode=mode) for m in (model, raised, reloaded)]
        for t in range(5):
            (base, v0), (up, v1), (again, _) = (r.act(image[:, t], text, prev[:, t], mask[:, t]) for r in runners)
            assert torch.allclose(up - base, shift.expand_as(up), atol=1e-6) and torch.equal(v0, v1)
            assert torch.equal(up, again)
    full = raised(image, text, prev, mask, torch.arange(5)[None], with_seg=False).logits
    plain = model(image, text, prev, mask, torch.arange(5)[None], with_seg=False).logits
    assert torch.allclose(full - plain, shift.expand_as(full), atol=1e-6)
    with pytest.raises(UserError, match="stop_logit_offset"):
        with_stop_logit_offset(model, float("nan"))
