"""``platform policy info|init|export`` through the real entry point."""

import json

import torch

from ovnav.cli import main


def test_info_json_lists_components(capsys):
    assert main(["policy", "info", "--config", "ovsegdt-siglip", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["total"] == sum(report["parameters"].values())
    assert report["trainable"] + report["frozen"] == report["total"]
    assert report["parameters"]["transformer"] == 10_490_368


def test_unknown_preset_is_a_user_error(capsys):
    assert main(["policy", "info", "--config", "ovsegdt-clip"]) == 2
    assert "choose one of" in capsys.readouterr().err


def test_init_then_info_and_export(tmp_path, capsys):
    ckpt = tmp_path / "tiny"
    assert main(["policy", "init", "--config", "tiny", "--out", str(ckpt), "--seed", "3"]) == 0
    assert main(["policy", "info", "--checkpoint", str(ckpt), "--json"]) == 0
    out = capsys.readouterr().out
    report = json.loads(out[out.index("{"):])
    assert report["metadata"]["seed"] == 3 and report["metadata"]["steps"] == 0
    assert main(["policy", "export", "--checkpoint", str(ckpt), "--out", str(tmp_path / "s.onnx"), "--json"]) == 0
    out = capsys.readouterr().out
    assert json.loads(out[out.index("{"):])["max_abs_diff"] <= 1e-4


def test_average_is_the_weighted_mean_of_the_weights(tmp_path, capsys):
    from ovnav.policy.checkpoint import load_checkpoint

    for seed in (1, 2):
        out = str(tmp_path / f"s{seed}")
        assert main(["policy", "init", "--config", "tiny", "--out", out, "--seed", str(seed)]) == 0
    soup = tmp_path / "soup"
    assert main(["policy", "average", str(tmp_path / "s1"), str(tmp_path / "s2"), "--weights", "1", "3",
                 "--out", str(soup), "--json"]) == 0
    out = capsys.readouterr().out
    report = json.loads(out[out.index("{"):])
    assert [s["weight"] for s in report["averaged_from"]] == [0.25, 0.75]
    a, b, mean = (load_checkpoint(p).model.state_dict() for p in (tmp_path / "s1", tmp_path / "s2", soup))
    for key, value in mean.items():
        expected = (0.25 * a[key].double() + 0.75 * b[key].double()).float()
        assert torch.equal(value, expected), key
    assert load_checkpoint(soup).metadata["averaged_from"][1]["path"] == str(tmp_path / "s2")


def test_average_refuses_other_networks_and_bad_weights(tmp_path, capsys):
    assert main(["policy", "init", "--config", "tiny", "--out", str(tmp_path / "tiny")]) == 0
    assert main(["policy", "init", "--config", "cpu-small", "--out", str(tmp_path / "small")]) == 0
    capsys.readouterr()
    assert main(["policy", "average", str(tmp_path / "tiny"), str(tmp_path / "small"), "--out",
                 str(tmp_path / "soup")]) == 2
    assert "config fields differ: " in capsys.readouterr().err and not (tmp_path / "soup").exists()
    assert main(["policy", "average", str(tmp_path / "tiny"), str(tmp_path / "tiny"), "--weights", "1",
                 "--out", str(tmp_path / "soup")]) == 2
    assert "one per checkpoint" in capsys.readouterr().err
    assert main(["policy", "average", str(tmp_path / "tiny"), "--out", str(tmp_path / "soup")]) == 2
    assert "at least two checkpoints" in capsys.readouterr().err and not (tmp_path / "soup").exists()
