"""``platform policy info|init|export`` through the real entry point."""

import json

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
