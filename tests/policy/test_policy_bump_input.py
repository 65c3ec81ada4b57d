"""The bump input (``PolicyConfig.bump_input``): the previous-action token says whether that action was a
blocked forward move. ``with_bump_input`` gives a trained network the input without changing what it
computes, ``prev_action_lr_scale`` lets its new rows move faster than the trained weights, and a policy
that takes it refuses observations without ``bumped``."""

import dataclasses

import numpy as np
import pytest
import torch

from policy_chunks import navigator_observation, navigator_with_grown_rows, random_chunk
from tiny_finetune import finetune
from ovnav.errors import UserError
from ovnav.learning.train_cli import init_network, policy_config_of
from ovnav.learning.trainer import param_groups
from ovnav.learning.update import set_learning_rate
from ovnav.policy.checkpoint import load_checkpoint, save_checkpoint
from ovnav.policy.config import config_from_dict, preset
from ovnav.policy.model import build_policy, with_bump_input


def test_step_token_values():
    plain = preset("tiny")
    bump = dataclasses.replace(plain, bump_input=True)
    assert (plain.prev_embedding_rows, bump.prev_embedding_rows) == (7, 14)
    assert plain.step_token(2, 1) == 2  # a network without the input ignores the bump
    assert [bump.step_token(p, b) for p, b in ((0, 0), (2, 0), (2, 1), (6, 1))] == [0, 2, 9, 13]
    tokens = bump.step_token(torch.tensor([1, 2, 3]), torch.tensor([0, 1, 1]))
    assert tokens.tolist() == [1, 9, 10]
    assert config_from_dict(bump.to_dict()) == bump


def test_with_bump_input_starts_as_the_same_function():
    torch.manual_seed(0)
    model = build_policy("tiny").eval()
    bumped = with_bump_input(model).eval()
    assert bumped.cfg.bump_input and bumped.prev_action_embedding.weight.shape[0] == 14
    x = random_chunk(model.cfg)
    with torch.no_grad():
        reference = model(**x, with_seg=False).logits
        for flags in (torch.zeros_like(x["prev_action"]), torch.ones_like(x["prev_action"])):
            out = bumped(**{**x, "prev_action": bumped.cfg.step_token(x["prev_action"], flags)}, with_seg=False)
            torch.testing.assert_close(out.logits, reference, rtol=0, atol=0)
        bumped.prev_action_embedding.weight[9] += 1.0  # training can now tell "bumped after FORWARD" apart
        flags = torch.ones_like(x["prev_action"])
        changed = bumped(**{**x, "prev_action": torch.full_like(flags, 9)}, with_seg=False).logits
        assert not torch.equal(changed, model(**{**x, "prev_action": torch.full_like(flags, 2)}, with_seg=False).logits)
    with pytest.raises(UserError, match="already takes the bump"):
        with_bump_input(bumped)


def test_train_init_with_bump_input(tmp_path):
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "ckpt", build_policy("tiny"), steps=0)
    settings = {"policy": None, "init": str(path), "bump_input": True}
    assert policy_config_of(settings) == dataclasses.replace(preset("tiny"), bump_input=True)
    network = init_network(settings)
    weights = network.prev_action_embedding.weight
    torch.testing.assert_close(weights[7:], weights[:7], rtol=0, atol=0)
    assert policy_config_of({"policy": "tiny", "bump_input": True}).bump_input
    assert not policy_config_of({"policy": None, "init": str(path)}).bump_input

    assert finetune(tmp_path, path, "--bump-input") == 0
    trained = load_checkpoint(tmp_path / "run" / "policy")
    assert trained.config.bump_input and trained.model.prev_action_embedding.weight.shape[0] == 14


def test_navigation_policy_reads_the_bump(tmp_path):
    policy = navigator_with_grown_rows(tmp_path, with_bump_input)
    obs = navigator_observation()
    probs = []
    for bumped in (0, 1):
        policy.reset()
        probs.append(policy.decide({**obs, "bumped": bumped})[1])
    assert not np.allclose(probs[0], probs[1])
    policy.reset()
    with pytest.raises(UserError, match="'bumped'"):
        policy.decide(obs)


def test_prev_action_lr_scale_moves_the_embedding_that_much_faster():
    torch.manual_seed(0)
    network = with_bump_input(build_policy("tiny"))
    assert len(param_groups(network, {"prev_action_embedding": 1.0})) == 1  # the default: one group (older runs resume)
    groups = param_groups(network, {"prev_action_embedding": 25.0, "goal_depth_embedding": 30.0})
    assert [len(g["params"]) for g in groups] == [len(list(network.parameters())) - 1, 1]
    assert groups[1]["params"][0] is network.prev_action_embedding.weight
    optimizer = torch.optim.Adam(groups, lr=1.0)
    set_learning_rate(optimizer, 1e-3)
    assert [g["lr"] for g in optimizer.param_groups] == [1e-3, pytest.approx(2.5e-2)]
    before = {name: p.detach().clone() for name, p in network.named_parameters()}
    for p in network.parameters():
        p.grad = torch.ones_like(p)
    optimizer.step()  # Adam's first step moves every weight by its lr
    moved = {name: (p.detach() - before[name]).abs().max().item() for name, p in network.named_parameters()}
    assert moved["prev_action_embedding.weight"] == pytest.approx(2.5e-2, rel=1e-3)
    assert moved["fusion.weight"] == pytest.approx(1e-3, rel=1e-3)
