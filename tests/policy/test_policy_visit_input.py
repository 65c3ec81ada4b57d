"""The visit input (``PolicyConfig.visit_input``, ``ovnav.nav.visits``): the previous-action token also says
whether the robot is back where it was and whether it faces where it came from, from odometry alone.
``with_visit_input`` gives a trained network the input without changing what it computes; the simulator's
``visits`` and the navigator's (from the odometry keys) are the same code."""

import dataclasses
import math

import numpy as np
import pytest
import torch

from policy_chunks import navigator_observation, navigator_with_grown_rows, random_chunk
from tiny_finetune import finetune
from ovnav.errors import UserError
from ovnav.learning.train_cli import init_network, policy_config_of
from ovnav.nav.visits import AHEAD, HERE, VisitMemory, visit_code
from ovnav.policy.checkpoint import load_checkpoint, save_checkpoint
from ovnav.policy.config import config_from_dict, preset
from ovnav.policy.model import build_policy, with_bump_input, with_visit_input


def test_turning_on_the_spot_is_not_a_return_but_coming_back_is():
    memory = VisitMemory()
    assert [memory.observe(0.0, 0.0, math.radians(30 * k)) for k in range(24)] == [0] * 24  # two turns on the spot
    assert [memory.observe(0.25 * k, 0.0, 0.0) for k in range(1, 5)] == [0] * 4  # out along +x
    assert memory.observe(1.0, 0.0, math.pi) == AHEAD  # turned round: 0.75 m ahead is where it came from
    back = [memory.observe(x, 0.0, math.pi) for x in (0.75, 0.5, 0.25, 0.0)]
    assert back == [AHEAD, HERE | AHEAD, HERE, HERE]  # HERE over positions driven past over 1 m ago; nothing
    # has been 0.75 m ahead (x < 0) of the last two
    memory.reset()
    assert memory.observe(0.0, 0.0, math.pi) == 0


def test_visit_code_thresholds():
    loop = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]  # 3 m driven, then back towards the start
    assert visit_code(loop, 0.29, 0.0, math.pi / 2) == HERE
    assert visit_code(loop, 0.31, 0.0, math.pi / 2) == 0
    assert visit_code([(0.0, 0.0), (0.4, 0.0)], 0.0, 0.1, math.pi / 2) == 0  # 0.8 m out and back: no return
    assert visit_code(loop, 0.0, -0.75, math.pi / 2) == AHEAD  # the start lies 0.75 m ahead
    assert visit_code([], 0.0, 0.0, 0.0) == 0


def test_step_token_values_with_visits():
    bump = dataclasses.replace(preset("tiny"), bump_input=True)
    both = dataclasses.replace(bump, visit_input=True)
    visits_only = dataclasses.replace(preset("tiny"), visit_input=True)
    assert (both.prev_embedding_rows, visits_only.prev_embedding_rows) == (56, 28)
    assert bump.step_token(2, 1, 3) == 9  # a network without the input ignores the code
    assert [both.step_token(p, b, v) for p, b, v in ((2, 0, 0), (2, 1, 0), (2, 0, 1), (2, 1, 3))] == [2, 9, 16, 51]
    assert visits_only.step_token(torch.tensor([1, 6]), torch.tensor([1, 1]), torch.tensor([2, 3])).tolist() == [15, 27]
    assert config_from_dict(both.to_dict()) == both


def test_with_visit_input_starts_as_the_same_function():
    torch.manual_seed(0)
    model = with_bump_input(build_policy("tiny")).eval()
    visiting = with_visit_input(model).eval()
    assert visiting.prev_action_embedding.weight.shape[0] == 56
    x = random_chunk(model.cfg)
    with torch.no_grad():
        reference = model(**x, with_seg=False).logits
        for code in range(4):
            tokens = x["prev_action"] + 14 * code
            torch.testing.assert_close(visiting(**{**x, "prev_action": tokens}, with_seg=False).logits, reference,
                                       rtol=0, atol=0)
    with pytest.raises(UserError, match="already takes the visit input"):
        with_visit_input(visiting)


def test_the_bump_added_after_the_visit_input_keeps_the_function():
    torch.manual_seed(0)
    model = with_visit_input(build_policy("tiny")).eval()
    with torch.no_grad():
        model.prev_action_embedding.weight[7:] += torch.randn(21, model.cfg.prev_action_dim)  # codes told apart
    both = with_bump_input(model).eval()
    x = random_chunk(model.cfg)
    codes = torch.randint(0, 4, x["prev_action"].shape)
    with torch.no_grad():
        reference = model(**{**x, "prev_action": model.cfg.step_token(x["prev_action"], 0, codes)}, with_seg=False)
        for bumped in (0, 1):
            tokens = both.cfg.step_token(x["prev_action"], bumped, codes)
            torch.testing.assert_close(both(**{**x, "prev_action": tokens}, with_seg=False).logits, reference.logits,
                                       rtol=0, atol=0)


def test_train_init_with_visit_input(tmp_path):
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "ckpt", build_policy("tiny"), steps=0)
    settings = {"policy": None, "init": str(path), "visit_input": True}
    assert policy_config_of(settings) == dataclasses.replace(preset("tiny"), visit_input=True)
    weights = init_network(settings).prev_action_embedding.weight
    torch.testing.assert_close(weights[21:], weights[:7], rtol=0, atol=0)

    assert finetune(tmp_path, path, "--visit-input", "--prev-action-lr-scale", "30") == 0
    trained = load_checkpoint(tmp_path / "run" / "policy")
    assert trained.config.visit_input
    rows = trained.model.prev_action_embedding.weight.detach()
    assert not torch.equal(rows[:7], rows[7:14]) or not torch.equal(rows[:7], rows[14:21])


def test_navigation_policy_reads_the_odometry(tmp_path):
    policy = navigator_with_grown_rows(tmp_path, with_visit_input)
    obs = {**navigator_observation(), "odom.x_m": 0.0, "odom.y_m": 0.0}

    def second_step(x_m: float, yaw_rad: float) -> np.ndarray:
        policy.reset()
        policy.decide({**obs, "odom.yaw_rad": 0.0})
        return policy.decide({**obs, "odom.x_m": x_m, "odom.yaw_rad": yaw_rad})[1]

    facing_start = second_step(0.75, math.pi)  # the start lies 0.75 m ahead: AHEAD
    facing_away, elsewhere = second_step(0.75, 0.0), second_step(3.0, 1.0)  # code 0 both
    assert not np.allclose(facing_start, facing_away)
    np.testing.assert_allclose(facing_away, elsewhere, rtol=0, atol=1e-6)  # the pose enters only through the code
    with pytest.raises(UserError, match="odom.yaw_rad"):
        policy.decide({k: v for k, v in obs.items()})
