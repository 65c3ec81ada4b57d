"""``platform train --context STEPS``: a checkpoint's network gets a longer or shorter attention window
without a weight changing, and the run trains and saves it with that window; a run from a checkpoint trains on
chunks as long as the window the checkpoint acts with, unless ``--context-length`` says otherwise."""

import json
from dataclasses import replace

import pytest
import torch

from policy_chunks import random_chunk
from tiny_finetune import finetune, tiny_init
from ovnav.cli import main
from ovnav.errors import UserError
from ovnav.learning.train_cli import policy_config_of
from ovnav.policy.checkpoint import load_checkpoint, save_checkpoint
from ovnav.policy.config import preset
from ovnav.policy.model import OVSegDT, build_policy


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


def test_a_run_from_a_checkpoint_trains_on_chunks_as_long_as_its_window(tmp_path):
    torch.manual_seed(0)
    tiny = build_policy("tiny")
    windowed = OVSegDT(replace(tiny.cfg, context=6))
    windowed.load_state_dict(tiny.state_dict())
    path = save_checkpoint(tmp_path / "ckpt", windowed, steps=0)
    assert finetune(tmp_path, path, steps=16, rollout_steps=8) == 0
    saved = json.loads((tmp_path / "run" / "config.json").read_text())
    assert saved["train"]["context_length"] == 6 and saved["policy_config"]["context"] == 6

    (tmp_path / "given").mkdir()
    assert finetune(tmp_path / "given", path, "--context-length", "4", steps=8, rollout_steps=8) == 0
    assert json.loads((tmp_path / "given" / "run" / "config.json").read_text())["train"]["context_length"] == 4
