"""``platform train --context STEPS``: a checkpoint's network gets a longer or shorter attention window
without a weight changing, and the run trains and saves it with that window."""

import json

import pytest
import torch

from policy_chunks import random_chunk
from tiny_finetune import finetune, tiny_init
from ovnav.cli import main
from ovnav.errors import UserError
from ovnav.learning.train_cli import policy_config_of
from ovnav.policy.checkpoint import load_checkpoint, save_checkpoint
from ovnav.policy.config import preset
from ovnav.policy.model import build_policy


def test_context_changes_the_window_and_no_weight(tmp_path):
    original, short, settings = tiny_init(tmp_path, context=3)
    short.eval()
    chunk = random_chunk(original.cfg)
    with torch.no_grad():
        full = original(**chunk, with_seg=False).logits
        windowed = short(**chunk, with_seg=False).logits
    torch.testing.assert_close(windowed[:, :3], full[:, :3], rtol=0, atol=0)  # the first 3 steps see all there is
    assert not torch.allclose(windowed[:, 3:], full[:, 3:])  # later ones no longer see the start
    with pytest.raises(UserError, match="context"):
        policy_config_of({**settings, "context": preset("tiny").max_positions + 1})


def test_train_with_context_saves_the_window_and_trains_on_chunks_that_long(tmp_path):
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "ckpt", build_policy("tiny"), steps=0)
    assert finetune(tmp_path, path, "--context", "6", steps=16, rollout_steps=8) == 0
    assert load_checkpoint(tmp_path / "run" / "policy").config.context == 6
    saved = json.loads((tmp_path / "run" / "config.json").read_text())
    assert saved["train"]["context_length"] == 6 and saved["policy_config"]["context"] == 6
    assert main(["train", "--resume", "--context", "8", "--out", str(tmp_path / "run")]) == 2  # a run keeps its window
