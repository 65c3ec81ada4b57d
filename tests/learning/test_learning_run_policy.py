"""``platform policy from-run``: a run's checkpoint.pt as a policy directory, equal to the one the run
writes when it finishes (``policy/``, or ``policy_ema/`` with ``--weight-average``); a folder that is not a
run, or a weight average asked of a run without one, is a clear error."""

import json

import torch

from ovnav.cli import main
from ovnav.nav import episodes as episode_io
from ovnav.nav.generate import GenerateConfig, generate
from ovnav.policy.checkpoint import load_checkpoint


def _train(init, episodes, run, *extra: str):
    """An 8-step DAgger run of the tiny preset (2 updates)."""
    assert main(["train", "--algo", "dagger", "--init", str(init), "--episodes", str(episodes), "--steps", "8",
                 "--envs", "1", "--rollout-steps", "4", "--in-process", "--image-size", "64x112", "--no-progress",
                 "--out", str(run), *extra]) == 0
    return run


def _assert_same_weights(a, b):
    assert a.config == b.config
    for name, value in b.model.state_dict().items():
        torch.testing.assert_close(a.model.state_dict()[name], value, rtol=0, atol=0)


def test_from_run_exports_the_latest_checkpoint(tmp_path, capsys):
    train = generate(["studio"], GenerateConfig(split="train", n=2, seed=0))
    episodes = episode_io.save(tmp_path / "train.json.gz", train, "train")
    assert main(["policy", "init", "--config", "tiny", "--out", str(tmp_path / "tiny")]) == 0
    run = _train(tmp_path / "tiny", episodes, tmp_path / "run", "--weight-ema", "0.5")
    capsys.readouterr()
    assert main(["policy", "from-run", str(run), "--out", str(tmp_path / "exported"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["steps"] == 8 and report["updates"] == 2 and report["algorithm"] == "dagger"
    exported = load_checkpoint(tmp_path / "exported")
    assert exported.metadata["steps"] == 8
    _assert_same_weights(exported, load_checkpoint(run / "policy"))

    assert main(["policy", "from-run", str(run), "--weight-average", "--out", str(tmp_path / "avg"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["weight_ema"] == 0.5 and report["steps"] == 8
    averaged = load_checkpoint(tmp_path / "avg")
    _assert_same_weights(averaged, load_checkpoint(run / "policy_ema"))
    assert any(not torch.equal(averaged.model.state_dict()[k], v) for k, v in exported.model.state_dict().items())

    plain = _train(tmp_path / "tiny", episodes, tmp_path / "plain")
    capsys.readouterr()
    assert main(["policy", "from-run", str(plain), "--weight-average", "--out", str(tmp_path / "y")]) == 2
    err = capsys.readouterr().err
    assert "--weight-ema" in err and "checkpoint.pt" in err and not (tmp_path / "y").exists()

    assert main(["policy", "from-run", str(tmp_path / "tiny"), "--out", str(tmp_path / "x")]) == 2
    assert "config.json" in capsys.readouterr().err and not (tmp_path / "x").exists()
