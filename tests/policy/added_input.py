"""Checks shared by the tests of inputs that a trained network is given later through a zero-initialised Linear
(``_with_zero_initialised_input``: the goal depth, the free space, the pose)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from tiny_finetune import bump_checkpoint_settings, finetune
from ovnav.cli import main
from ovnav.errors import UserError
from ovnav.learning.train_cli import init_network, policy_config_of
from ovnav.policy.checkpoint import load_checkpoint, read_config, save_checkpoint
from ovnav.policy.model import OVSegDT, build_policy
from ovnav.policy.navigator import NavigationPolicy


def check_starts_as_the_same_function(model, grow, x: dict, name: str, values: tuple, module: str, column: int,
                                      what: str) -> None:
    """``grow(model)`` computes ``model``'s logits on chunk ``x`` whatever the new input ``name`` holds (each of the
    two tensors ``values``), tells them apart once column ``column`` of its ``module`` moves, and is refused a chunk
    without the input (and ``model`` one with it, and ``grow`` a network that takes it already, naming ``what``)."""
    grown = grow(model).eval()
    first, second = values
    with torch.no_grad():
        reference = model(**x, with_seg=False).logits
        for value in values:
            torch.testing.assert_close(grown(**x, with_seg=False, **{name: value}).logits, reference, rtol=0, atol=0)
        getattr(grown, module).weight[:, column] += 1.0
        assert not torch.equal(grown(**x, with_seg=False, **{name: first}).logits,
                               grown(**x, with_seg=False, **{name: second}).logits)
    with pytest.raises(UserError, match=f"pass {name}"):
        grown(**x)
    with pytest.raises(UserError, match=f"no {what}"):
        model(**x, **{name: first})
    with pytest.raises(UserError, match=f"already takes the {what}"):
        grow(grown)


def check_train_init_adds(tmp_path: Path, flag: str, module: str, *options: str, steps: int = 8) -> OVSegDT:
    """A run ``--init`` from the tiny network with the bump input and ``options`` (which ask for the input ``flag``, a
    ``PolicyConfig`` field): its network is the checkpoint's with ``flag`` set and ``module`` at zero, and the short
    run ends with that config; returns the trained network."""
    path, settings = bump_checkpoint_settings(tmp_path, flag)
    config = policy_config_of(settings)
    assert config == dataclasses.replace(load_checkpoint(path).config, **{flag: True})
    network = init_network(settings)
    assert network.cfg == config and not getattr(network, module).weight.any()
    assert finetune(tmp_path, path, *options, steps=steps) == 0
    assert read_config(tmp_path / "run" / "policy") == config
    return load_checkpoint(tmp_path / "run" / "policy").model


def check_navigator_reads_the_depth(policy_dir: Path, mask: np.ndarray, depths_m: tuple[float, float]) -> None:
    """The policy in ``policy_dir`` decides differently on two flat depth images (``depths_m``) of the (H, W)
    ``mask``'s size, and refuses an observation without ``depth_m``."""
    policy = NavigationPolicy(policy_dir)
    h, w = mask.shape
    obs = {"rgb": np.zeros((h, w, 3), np.uint8), "goal_mask": mask, "prev_action": 0,
           "goal_embedding": np.zeros(policy.config.text_dim, np.float32)}
    probs = []
    for distance_m in depths_m:
        policy.reset()
        probs.append(policy.decide({**obs, "depth_m": np.full((h, w), distance_m, np.float32)})[1])
    assert not np.allclose(probs[0], probs[1])
    policy.reset()
    with pytest.raises(UserError, match="'depth_m'"):
        policy.decide(obs)


def grown_policy_dir(out: Path, grow, module: str) -> Path:
    """A tiny random policy grown by ``grow`` whose new ``module`` has every weight 0.5 (so the input matters),
    saved to ``out``."""
    torch.manual_seed(0)
    model = grow(build_policy("tiny"))
    with torch.no_grad():
        getattr(model, module).weight.fill_(0.5)
    return save_checkpoint(out, model, steps=0, data="random init")


def check_runs_and_replays(policy_dir: Path, tmp_path: Path, capsys) -> None:
    """``platform run`` drives the policy in ``policy_dir`` in the studio for 3 steps while recording, and the
    recording kept the depth, so the same policy replays it."""
    assert main(["run", "--backend", "sim", "--scene", "studio", "--policy", str(policy_dir), "--goal", "bed",
                 "--max-steps", "3", "--topdown", str(tmp_path / "t.png"), "--record", str(tmp_path / "r.mcap"),
                 "--quiet", "--json"]) == 0
    capsys.readouterr()
    assert main(["run", "--backend", "replay", "--log", str(tmp_path / "r.mcap"), "--policy", str(policy_dir),
                 "--topdown", str(tmp_path / "replay.png"), "--quiet", "--json"]) == 0
    capsys.readouterr()
