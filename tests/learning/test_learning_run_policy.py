"""``platform policy from-run``: a run's checkpoint.pt as a policy directory, equal to the one the run
writes when it finishes; a folder that is not a run is a clear error."""

import json

import torch

from ovnav.cli import main
from ovnav.nav import episodes as episode_io
from ovnav.nav.generate import GenerateConfig, generate
from ovnav.policy.checkpoint import load_checkpoint


def test_from_run_exports_the_latest_checkpoint(tmp_path, capsys):
    train = generate(["studio"], GenerateConfig(split="train", n=2, seed=0))
    episodes = episode_io.save(tmp_path / "train.json.gz", train, "train")
    assert main(["policy", "init", "--config", "tiny", "--out", str(tmp_path / "tiny")]) == 0
    run = tmp_path / "run"
    assert main(["train", "--algo", "dagger", "--init", str(tmp_path / "tiny"), "--episodes", str(episodes),
                 "--steps", "8", "--envs", "1", "--rollout-steps", "4", "--in-process", "--image-size", "64x112",
                 "--no-progress", "--out", str(run)]) == 0
    capsys.readouterr()
    assert main(["policy", "from-run", str(run), "--out", str(tmp_path / "exported"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["steps"] == 8 and report["updates"] == 2 and report["algorithm"] == "dagger"
    exported, final = load_checkpoint(tmp_path / "exported"), load_checkpoint(run / "policy")
    assert exported.config == final.config and exported.metadata["steps"] == 8
    for name, value in final.model.state_dict().items():
        torch.testing.assert_close(exported.model.state_dict()[name], value, rtol=0, atol=0)

    assert main(["policy", "from-run", str(tmp_path / "tiny"), "--out", str(tmp_path / "x")]) == 2
    assert "config.json" in capsys.readouterr().err and not (tmp_path / "x").exists()
