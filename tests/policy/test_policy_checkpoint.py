"""Checkpoints: round trip with buffers and metadata, atomic replace, clear errors, no pickle."""

import json

import pytest
import torch

from ovnav.errors import UserError
from ovnav.policy.checkpoint import load_checkpoint, save_checkpoint
from ovnav.policy.model import build_policy


def _trained_tiny():
    torch.manual_seed(0)
    model = build_policy("tiny")
    model.train()
    masks = (torch.rand(2, 3, 224, 224) > 0.6).float()
    model(torch.randn(2, 3, model.cfg.image_dim), torch.randn(2, model.cfg.text_dim),
          torch.zeros(2, 3, dtype=torch.long), masks, torch.arange(3).expand(2, -1), with_seg=False)
    return model.eval()


def test_round_trip_restores_weights_buffers_and_metadata(tmp_path):
    model = _trained_tiny()
    path = save_checkpoint(tmp_path / "ckpt", model, steps=1234, data="scenes: apt_000-003, split train",
                           algorithm="ealm")
    assert sorted(p.name for p in path.iterdir()) == ["config.json", "metadata.json", "model.safetensors"]
    loaded = load_checkpoint(path)
    assert loaded.config == model.cfg
    for (name, a), (_, b) in zip(model.state_dict().items(), loaded.model.state_dict().items()):
        assert torch.equal(a, b), name
    assert float(loaded.model.goal_mask_encoder.normalise.count) > 0
    meta = loaded.metadata
    assert meta["steps"] == 1234 and meta["data"].startswith("scenes") and meta["algorithm"] == "ealm"
    assert meta["format_version"] == 1 and meta["commit"] and meta["parameters"]["trainable"] > 0
    assert not loaded.model.training
    with open(path / "model.safetensors", "rb") as f:
        header_len = int.from_bytes(f.read(8), "little")
        assert json.loads(f.read(header_len))["__metadata__"]["format"] == "ovnav-policy"


def test_save_replaces_atomically_and_leaves_no_temp(tmp_path):
    model = _trained_tiny()
    save_checkpoint(tmp_path / "ckpt", model, steps=1)
    save_checkpoint(tmp_path / "ckpt", model, steps=2)
    assert [p.name for p in tmp_path.iterdir()] == ["ckpt"]
    assert load_checkpoint(tmp_path / "ckpt").metadata["steps"] == 2


def test_missing_and_corrupt_checkpoints_fail_clearly(tmp_path):
    with pytest.raises(UserError, match="no policy checkpoint"):
        load_checkpoint(tmp_path / "absent")
    path = save_checkpoint(tmp_path / "ckpt", _trained_tiny())
    (path / "model.safetensors").write_bytes(b"\x00garbage")
    with pytest.raises(UserError, match="corrupt"):
        load_checkpoint(path)
    path = save_checkpoint(tmp_path / "ckpt2", _trained_tiny())
    (path / "config.json").write_text("{not json")
    with pytest.raises(UserError, match="config.json"):
        load_checkpoint(path)
    path = save_checkpoint(tmp_path / "ckpt3", _trained_tiny())
    config = json.loads((path / "config.json").read_text())
    config["d_model"] = 64
    (path / "config.json").write_text(json.dumps(config))
    with pytest.raises(UserError, match="does not match"):
        load_checkpoint(path)
    (path / "metadata.json").unlink()
    with pytest.raises(UserError, match="lacks metadata.json"):
        load_checkpoint(path)


def test_navigation_policy_hook_acts_on_env_observations(tmp_path):
    import numpy as np

    from ovnav.policy.checkpoint import load_navigation_policy

    path = save_checkpoint(tmp_path / "ckpt", _trained_tiny())
    policy = load_navigation_policy(path, seed=0)
    rng = np.random.default_rng(0)
    obs = {"rgb": rng.integers(0, 256, (640, 360, 3), dtype=np.uint8),
           "goal_mask": (rng.random((640, 360)) > 0.9).astype(np.uint8),
           "goal_embedding": np.full(384, 384 ** -0.5, dtype=np.float32), "prev_action": 0, "goal_text": "sofa"}
    policy.reset()
    actions = [policy.act(dict(obs, prev_action=p)) for p in (0, 1, 2)]
    assert all(0 <= a < 4 for a in actions)
    assert policy.runner.step_index.tolist() == [3]
    policy.reset()
    assert policy.runner.step_index.tolist() == [0]
    with pytest.raises(UserError, match="text encoder"):
        policy.act(dict(obs, goal_embedding=np.zeros(768, np.float32)))
