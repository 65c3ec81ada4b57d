"""The training config: Table B defaults, documented fields, saved/resumed resolution, clear errors."""

import argparse
from dataclasses import fields

import pytest

from ovnav.errors import UserError
from ovnav.learning import train_cli
from ovnav.learning.config import TrainConfig, field_docs, load_config, save_config


def test_defaults_are_table_b():
    c = TrainConfig()
    assert (c.clip_param, c.ppo_epochs, c.num_minibatches, c.value_loss_coef, c.entropy_coef) == (0.2, 1, 2, 0.5, 0.01)
    assert (c.lr, c.adam_eps, c.max_grad_norm, c.rollout_steps, c.gamma, c.gae_lambda) == (
        2.5e-4, 1e-5, 0.2, 100, 0.99, 0.95)
    assert c.use_gae and not c.normalize_advantage and not c.linear_clip_decay and c.lr_schedule == "linear"
    assert (c.reward_window, c.num_envs, c.ealm_h_low, c.ealm_h_high, c.ealm_lambda_mode) == (50, 40, 0.35, 0.75, "ema")
    assert c.shuffle_position_ids and c.context_length == 100 and c.max_positions == 500


def test_every_field_has_a_help_text():
    docs = field_docs(TrainConfig)
    assert sorted(docs) == sorted(f.name for f in fields(TrainConfig))


def test_bad_values_name_the_field():
    with pytest.raises(UserError, match="algo"):
        TrainConfig(algo="reinforce").validate()
    with pytest.raises(UserError, match="ealm_h_high"):
        TrainConfig(ealm_h_low=0.8).validate()
    with pytest.raises(UserError, match="unknown training config field"):
        TrainConfig.from_dict({"learning_rate": 1.0})


def _args(argv):
    parser = argparse.ArgumentParser()
    train_cli.add_arguments(parser)
    return parser.parse_args(argv)


def test_resume_keeps_saved_values_and_applies_only_given_options(tmp_path):
    first, settings = train_cli.resolve_run(_args(["--out", str(tmp_path), "--algo", "ppo", "--ppo-epochs", "3",
                                                   "--episodes", "x.json"]))
    assert first.algo == "ppo" and first.ppo_epochs == 3 and first.lr == 2.5e-4 and settings["policy"] == "cpu-small"
    save_config(first, tmp_path / "config.json", settings)
    (tmp_path / "checkpoint.pt").write_bytes(b"")
    with pytest.raises(UserError, match="--resume"):
        train_cli.resolve_run(_args(["--out", str(tmp_path)]))
    resumed, saved = train_cli.resolve_run(_args(["--out", str(tmp_path), "--resume", "--steps", "999"]))
    assert resumed.algo == "ppo" and resumed.ppo_epochs == 3 and resumed.total_steps == 999
    assert saved["episodes"] == "x.json"
    assert load_config(tmp_path / "config.json")[0] == first


def test_a_resumed_run_keeps_the_command_that_started_it():
    started = train_cli.run_commands({}, False, ["platform", "train", "--lr", "1e-4"])
    assert started == {"command": ["platform", "train", "--lr", "1e-4"], "resumed_with": []}
    once = train_cli.run_commands(started, True, ["platform", "train", "--resume", "--steps", "56000"])
    twice = train_cli.run_commands(once, True, ["platform", "train", "--resume"])
    assert twice == {"command": ["platform", "train", "--lr", "1e-4"],
                     "resumed_with": [["platform", "train", "--resume", "--steps", "56000"],
                                      ["platform", "train", "--resume"]]}
