"""The goal-heading head (``PolicyConfig.goal_heading_head``): a trained network given the head acts exactly as
before (in the chunk forward and in the navigator, whose checkpoint keeps the head), ``platform train
--goal-heading-loss-coef`` from a checkpoint adds it and trains it, and a resumed run without it is refused."""

import csv
import dataclasses
import math

import numpy as np
import pytest
import torch

from policy_chunks import navigator_observation, random_chunk
from tiny_finetune import bump_checkpoint_settings, finetune
from ovnav.errors import UserError
from ovnav.learning.config import TrainConfig
from ovnav.learning.train_cli import check_goal_heading, init_network, policy_config_of
from ovnav.policy.checkpoint import load_checkpoint, load_navigation_policy, read_config, save_checkpoint
from ovnav.policy.model import build_policy, with_goal_heading_head


def test_with_goal_heading_head_acts_as_before():
    torch.manual_seed(0)
    model = build_policy("tiny").eval()
    grown = with_goal_heading_head(model).eval()
    assert grown.cfg == dataclasses.replace(model.cfg, goal_heading_head=True)
    assert grown.goal_heading_head.out_features == 13 and model.goal_heading_head is None
    x = random_chunk(model.cfg)
    with torch.no_grad():
        before, after = model(**x), grown(**x)
    torch.testing.assert_close(after.logits, before.logits, rtol=0, atol=0)
    torch.testing.assert_close(after.values, before.values, rtol=0, atol=0)
    with pytest.raises(UserError, match="already has the goal-heading head"):
        with_goal_heading_head(grown)


def test_navigator_of_a_checkpoint_with_the_head_decides_as_without_it(tmp_path):
    torch.manual_seed(0)
    model = build_policy("tiny")
    plain = load_navigation_policy(save_checkpoint(tmp_path / "plain", model, steps=0), seed=0)
    grown_dir = save_checkpoint(tmp_path / "grown", with_goal_heading_head(model), steps=0)
    assert read_config(grown_dir).goal_heading_head
    grown = load_navigation_policy(grown_dir, seed=0)
    for step in range(3):
        obs = navigator_observation(prev_action=step % 3, seed=step)
        np.testing.assert_array_equal(grown.decide(obs)[1], plain.decide(obs)[1])


def test_train_init_with_the_goal_heading_loss_adds_and_trains_the_head(tmp_path):
    path, settings = bump_checkpoint_settings(tmp_path, "goal_heading_head")
    config = policy_config_of(settings)
    assert config == dataclasses.replace(load_checkpoint(path).config, goal_heading_head=True)
    assert not any(p.any() for p in init_network(settings).goal_heading_head.parameters())  # starts at zero
    assert finetune(tmp_path, path, "--goal-heading-loss-coef", "0.5", "--dagger-replay-steps", "32",
                    "--dagger-replay-minibatches", "1", steps=8) == 0
    assert read_config(tmp_path / "run" / "policy") == config
    trained = load_checkpoint(tmp_path / "run" / "policy").model
    assert trained.goal_heading_head.weight.any() and trained.goal_heading_head.bias.any()  # it learned
    rows = list(csv.DictReader(open(tmp_path / "run" / "metrics.csv")))
    for row in rows:  # a cross-entropy over 13 codes, on the fresh rollout and on the replay
        for key in ("loss/goal_heading", "replay/goal_heading_loss"):
            assert 0.0 < float(row[key]) < 3 * math.log(13), (key, row[key])


def test_goal_heading_loss_on_a_network_without_the_head_is_refused(tmp_path):
    headless = build_policy("tiny").cfg
    check_goal_heading(TrainConfig(), headless, tmp_path)  # off: nothing to check
    check_goal_heading(TrainConfig(goal_heading_loss_coef=0.5), dataclasses.replace(headless, goal_heading_head=True),
                       tmp_path)
    with pytest.raises(UserError, match="has no goal-heading head"):
        check_goal_heading(TrainConfig(goal_heading_loss_coef=0.5), headless, tmp_path)
