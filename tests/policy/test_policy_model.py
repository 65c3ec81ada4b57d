"""OVSegDT network: shapes and dtypes, attention masking, determinism, parameter counts."""

import dataclasses

import pytest
import torch

from ovnav.errors import UserError
from ovnav.policy.config import PolicyConfig, config_from_dict, preset
from ovnav.policy.model import OVSegDT, attention_allowed, build_policy, parameter_counts


def _inputs(cfg: PolicyConfig, b: int, t: int, seed: int = 0, uint8_masks: bool = False):
    g = torch.Generator().manual_seed(seed)
    masks = torch.rand(b, t, cfg.mask_px, cfg.mask_px, generator=g) > 0.8
    return dict(
        image_features=torch.randn(b, t, cfg.image_dim, generator=g),
        text=torch.randn(b, cfg.text_dim, generator=g),
        prev_action=torch.randint(0, cfg.prev_action_tokens, (b, t), generator=g),
        goal_mask=masks.to(torch.uint8) if uint8_masks else masks.float(),
        positions=torch.randint(0, cfg.max_positions - t + 1, (b, 1), generator=g) + torch.arange(t),
    )


def test_forward_shapes_and_dtypes():
    torch.manual_seed(0)
    model = build_policy("tiny").eval()
    cfg = model.cfg
    inputs = _inputs(cfg, b=3, t=7, uint8_masks=True)
    out = model(**inputs)
    assert out.logits.shape == (3, 7, cfg.n_actions) and out.logits.dtype == torch.float32
    assert out.values.shape == (3, 7) and out.values.dtype == torch.float32
    assert out.hidden.shape == (3, 7, cfg.d_model)
    assert out.seg_logits.shape == (3, 7, 64, 64) and cfg.seg_px == 64
    per_step_text = dict(inputs, text=inputs["text"][:, None].expand(-1, 7, -1))
    torch.testing.assert_close(model(**per_step_text).logits, out.logits)
    assert model(**inputs, with_seg=False).seg_logits is None


def test_actor_starts_near_uniform():
    torch.manual_seed(0)
    model = build_policy("tiny").eval()
    logits = model(**_inputs(model.cfg, 2, 5), with_seg=False).logits
    assert logits.abs().max() < 0.2  # orthogonal init with gain 0.01


def test_causal_and_chunk_independent():
    """A step never depends on later steps, other segments or padded tokens."""
    torch.manual_seed(0)
    model = build_policy("tiny").eval()
    inputs = _inputs(model.cfg, 1, 8)
    base = model(**inputs, with_seg=False).logits
    changed = {k: v.clone() for k, v in inputs.items()}
    changed["image_features"][:, 5:] += 3.0
    after = model(**changed, with_seg=False).logits
    torch.testing.assert_close(after[:, :5], base[:, :5])
    assert not torch.allclose(after[:, 5:], base[:, 5:])
    segments = torch.tensor([[0, 0, 0, 0, 0, 1, 1, 1]])
    seg_out = model(**changed, segment_ids=segments, with_seg=False).logits
    alone = model(**{k: v[:, 5:] for k, v in changed.items() if k != "text"}, text=changed["text"],
                  with_seg=False).logits
    torch.testing.assert_close(seg_out[:, 5:], alone, atol=1e-5, rtol=1e-5)
    valid = torch.tensor([[True, True, False, True, True, True, True, True]])
    padded = {k: v.clone() for k, v in inputs.items()}
    padded["image_features"][:, 2] += 5.0
    torch.testing.assert_close(model(**padded, valid=valid, with_seg=False).logits[:, 3:],
                               model(**inputs, valid=valid, with_seg=False).logits[:, 3:])


def test_attention_allowed_window():
    allowed = attention_allowed(torch.arange(6)[None], context=3)[0]
    assert allowed[5].tolist() == [False, False, False, True, True, True]
    assert allowed[0].tolist() == [True] + [False] * 5


def test_seeded_build_and_forward_are_deterministic():
    torch.manual_seed(7)
    a = build_policy("tiny").eval()
    torch.manual_seed(7)
    b = build_policy("tiny").eval()
    for (name, pa), (_, pb) in zip(a.state_dict().items(), b.state_dict().items()):
        assert torch.equal(pa, pb), name
    inputs = _inputs(a.cfg, 2, 6, seed=3)
    out_a, out_b = a(**inputs), b(**inputs)
    assert torch.equal(out_a.logits, out_b.logits) and torch.equal(out_a.seg_logits, out_b.seg_logits)


def test_running_mask_statistics_update_only_in_training():
    torch.manual_seed(0)
    model = build_policy("tiny")
    norm = model.goal_mask_encoder.normalise
    model.eval()
    model(**_inputs(model.cfg, 1, 2), with_seg=False)
    assert float(norm.count) == 0
    model.train()
    inputs = _inputs(model.cfg, 2, 3)
    model(**inputs, with_seg=False)
    pooled = torch.nn.functional.avg_pool2d(inputs["goal_mask"].reshape(-1, 1, 224, 224), 2)
    assert float(norm.count) == pooled.numel()
    torch.testing.assert_close(norm.mean.flatten(), pooled.mean().reshape(1))
    torch.testing.assert_close(norm.var.flatten(), pooled.var(unbiased=False).reshape(1))


def test_paper_preset_parameter_counts():
    """method.md: SigLIP 92.9M, mask encoder ~1.5M, transformer ~10.5M, seg head ~7M. The paper's
    "about 130M" also counts the authors' unused 32000 x 512 token table (16.4M), not built here."""
    counts = parameter_counts("ovsegdt-siglip")
    parts = counts["components"]
    assert parts["image_encoder (siglip-b16-256, frozen)"] == 92_930_304
    assert 1.4e6 < parts["goal_mask_encoder"] < 1.6e6
    assert 10.4e6 < parts["transformer"] < 10.6e6
    assert 6.8e6 < parts["seg_head"] < 7.2e6
    assert parts["fusion"] == 1696 * 512 + 512
    assert parts["prev_action_embedding"] == 7 * 32
    assert parts["actor"] == 512 * 4 + 4 and parts["critic"] == 513
    assert counts["total"] == counts["trainable"] + counts["frozen"]
    assert 112e6 < counts["total"] < 114e6
    assert 128.5e6 < counts["total"] + 32_000 * 512 < 130.5e6


def test_siglip_tower_counts_92_9m_on_meta():
    from ovnav.policy.siglip_vit import SiglipVisionTower

    with torch.device("meta"):
        tower = SiglipVisionTower()
    assert sum(p.numel() for p in tower.parameters()) == 92_930_304


def test_config_json_round_trip_and_errors():
    cfg = preset("cpu-small")
    import json

    assert config_from_dict(json.loads(cfg.to_json())) == cfg
    with pytest.raises(UserError, match="unknown policy config fields"):
        config_from_dict({"d_modle": 3})
    with pytest.raises(UserError, match="multiple of n_heads"):
        OVSegDT(dataclasses.replace(cfg, n_heads=5))
    with pytest.raises(UserError, match="cpu-small"):
        preset("cpu-large")
