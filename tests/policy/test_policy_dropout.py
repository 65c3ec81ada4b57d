"""``platform train --dropout P``: dropout on the image features and the transformer's residual branches in
training updates only; in eval mode (acting, evaluation) the network computes exactly what it does without it."""

import json

import pytest
import torch

from policy_chunks import random_chunk
from tiny_finetune import finetune, tiny_init
from ovnav.cli import main
from ovnav.errors import UserError
from ovnav.learning.train_cli import policy_config_of
from ovnav.policy.checkpoint import load_checkpoint, save_checkpoint
from ovnav.policy.model import build_policy


def test_dropout_acts_in_training_mode_only(tmp_path):
    plain, dropped, settings = tiny_init(tmp_path, dropout=0.3)
    chunk = random_chunk(plain.cfg)
    with torch.no_grad():
        reference = plain(**chunk, with_seg=False).logits
        torch.testing.assert_close(dropped.eval()(**chunk, with_seg=False).logits, reference, rtol=0, atol=0)
        dropped.train()
        first, second = (dropped(**chunk, with_seg=False).logits for _ in range(2))
    assert not torch.allclose(first, reference) and not torch.allclose(first, second)
    with pytest.raises(UserError, match="dropout"):
        policy_config_of({**settings, "dropout": 1.0})


def test_train_with_dropout_saves_it_and_a_run_keeps_it(tmp_path):
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "ckpt", build_policy("tiny"), steps=0)
    assert finetune(tmp_path, path, "--dropout", "0.2", steps=16, rollout_steps=8) == 0
    trained = load_checkpoint(tmp_path / "run" / "policy")
    assert trained.config.dropout == 0.2 and not trained.model.training
    saved = json.loads((tmp_path / "run" / "config.json").read_text())
    assert saved["policy_config"]["dropout"] == 0.2
    assert main(["train", "--resume", "--dropout", "0.1", "--out", str(tmp_path / "run")]) == 2
