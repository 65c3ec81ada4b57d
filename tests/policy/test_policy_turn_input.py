"""The turn input (``PolicyConfig.turn_input``, ``ovnav.nav.turns``): the previous-action token also says how many
turns the robot has made since it last moved forward. ``with_turn_input`` gives a trained network the input
without changing what it computes; the navigator counts the code from the observations' actions, as the env does."""

import dataclasses

import pytest
import torch

from policy_chunks import navigator_observation, navigator_with_grown_rows, random_chunk
from tiny_finetune import bump_checkpoint_settings, finetune
from ovnav.errors import UserError
from ovnav.learning.train_cli import init_network, policy_config_of
from ovnav.policy.checkpoint import load_checkpoint
from ovnav.policy.config import config_from_dict, preset
from ovnav.policy.model import build_policy, with_bump_input, with_turn_input, with_visit_input


def test_step_token_values_with_turns():
    bump = dataclasses.replace(preset("tiny"), bump_input=True)
    turns = dataclasses.replace(bump, turn_input=True)
    every = dataclasses.replace(turns, visit_input=True)
    assert (turns.prev_embedding_rows, every.prev_embedding_rows) == (98, 392)
    assert bump.step_token(2, 1, 0, 5) == 9  # a network without the input ignores the code
    assert [turns.step_token(p, b, 0, t) for p, b, t in ((2, 0, 0), (2, 1, 0), (2, 0, 1), (3, 1, 6))] == [2, 9, 16, 94]
    assert every.step_token(torch.tensor([3, 3]), torch.tensor([1, 1]), torch.tensor([3, 3]), torch.tensor([0, 6])
                            ).tolist() == [52, 388]  # 3 + 7 + 14 * 3, then + 56 * 6
    assert config_from_dict(every.to_dict()) == every


def test_with_turn_input_starts_as_the_same_function():
    torch.manual_seed(0)
    model = with_visit_input(with_bump_input(build_policy("tiny"))).eval()
    with torch.no_grad():
        model.prev_action_embedding.weight.add_(torch.randn_like(model.prev_action_embedding.weight))
    turning = with_turn_input(model).eval()
    assert turning.prev_action_embedding.weight.shape[0] == 56 * 7
    x = random_chunk(model.cfg)
    bumped, visits = torch.randint(0, 2, x["prev_action"].shape), torch.randint(0, 4, x["prev_action"].shape)
    with torch.no_grad():
        reference = model(**{**x, "prev_action": model.cfg.step_token(x["prev_action"], bumped, visits)},
                          with_seg=False).logits
        for code in range(7):
            tokens = turning.cfg.step_token(x["prev_action"], bumped, visits, code)
            torch.testing.assert_close(turning(**{**x, "prev_action": tokens}, with_seg=False).logits, reference,
                                       rtol=0, atol=0)
    with pytest.raises(UserError, match="already takes the turn input"):
        with_turn_input(turning)


def test_train_init_with_turn_input(tmp_path):
    path, settings = bump_checkpoint_settings(tmp_path, "turn_input")
    assert policy_config_of(settings) == dataclasses.replace(preset("tiny"), bump_input=True, turn_input=True)
    weights = init_network(settings).prev_action_embedding.weight.detach()
    torch.testing.assert_close(weights[14 * 6:], weights[:14], rtol=0, atol=0)

    assert finetune(tmp_path, path, "--turn-input", "--prev-action-lr-scale", "30") == 0
    trained = load_checkpoint(tmp_path / "run" / "policy")
    assert trained.config.turn_input
    rows = trained.model.prev_action_embedding.weight.detach()
    assert not torch.equal(rows[14:28], weights[14:28])  # the one-turn block only learns from steps after a turn


def test_navigation_policy_counts_the_turns(tmp_path):
    policy = navigator_with_grown_rows(tmp_path, with_turn_input)
    seen = []
    act = policy.runner.act
    policy.runner.act = lambda features, text, prev, *args, **kwargs: (seen.append(int(prev)),
                                                                       act(features, text, prev, *args, **kwargs))[1]
    tokens = [0, 3, 4, 3, 3, 2, 3]  # start, left, right, left, left, forward, left
    for token in tokens:
        policy.decide(navigator_observation(prev_action=token))
    assert seen == [0, 3 + 7, 4 + 7, 3 + 14, 3 + 14, 2, 3 + 7]  # codes 0, 1, 1, 2, 2, 0, 1
    policy.reset()
    for token in (0, 3):
        policy.decide(navigator_observation(prev_action=token))
    assert seen[-2:] == [0, 3 + 7]  # a new episode counts from 0
