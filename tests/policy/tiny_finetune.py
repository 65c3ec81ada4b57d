"""A short ``platform train --init`` run from a checkpoint, for the tests of options that change its network."""

import dataclasses
from pathlib import Path

import torch

from ovnav.cli import main
from ovnav.learning.train_cli import init_network, policy_config_of
from ovnav.nav import episodes as episode_io
from ovnav.nav.generate import GenerateConfig, generate
from ovnav.policy.checkpoint import load_checkpoint, save_checkpoint
from ovnav.policy.config import preset
from ovnav.policy.model import OVSegDT, build_policy, with_bump_input


def finetune(tmp_path: Path, init: Path, *options: str, steps: int = 8, rollout_steps: int = 4) -> int:
    """DAgger from ``init`` with ``options`` on two generated studio episodes, one in-process env at 64 x 112,
    into ``tmp_path / "run"``; returns the command's exit code."""
    train = generate(["studio"], GenerateConfig(split="train", n=2, seed=0))
    episodes = episode_io.save(tmp_path / "train.json.gz", train, "train")
    return main(["train", "--algo", "dagger", "--init", str(init), *options, "--episodes", str(episodes),
                 "--steps", str(steps), "--envs", "1", "--rollout-steps", str(rollout_steps), "--in-process",
                 "--image-size", "64x112", "--no-progress", "--out", str(tmp_path / "run")])


def bump_checkpoint_settings(tmp_path: Path, flag: str) -> tuple[Path, dict]:
    """The tiny network with the bump input, seeded and saved to ``tmp_path / "ckpt"``, and the training settings
    that ``--init`` it with the input ``flag`` (a ``PolicyConfig`` field) added."""
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "ckpt", with_bump_input(build_policy("tiny")), steps=0)
    return path, {"policy": None, "init": str(path), flag: True}


def tiny_init(tmp_path: Path, **options) -> tuple[OVSegDT, OVSegDT, dict]:
    """The tiny network, seeded and saved to ``tmp_path / "ckpt"``, and the network a run ``--init`` from it with
    ``options`` (``PolicyConfig`` fields a train option sets, e.g. ``context=3``) trains, built as the trainer builds
    it, after checking its config is the tiny one with ``options``; returns (the checkpoint's network in eval mode,
    the run's network, the run's settings)."""
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "ckpt", build_policy("tiny"), steps=0)
    settings = {"policy": None, "init": str(path), **options}
    assert policy_config_of(settings) == dataclasses.replace(preset("tiny"), **options)
    run_network = build_policy(policy_config_of(settings))
    run_network.load_state_dict(init_network(settings).state_dict())
    return load_checkpoint(path).model.eval(), run_network, settings
