"""``platform experiment predicted-masks`` end to end at toy scale: every Table H variant is evaluated
per seed, the fine-tuning runs train on predicted masks from the given policy, and the table has t-tests."""

import json
import math

import pytest

from ovnav.cli import main
from ovnav.nav import episodes as episode_io
from ovnav.nav.generate import GenerateConfig, generate


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("table_h")
    train = episode_io.save(root / "train.json.gz", generate(["studio"], GenerateConfig(split="train", n=2, seed=0)),
                            "train")
    val = episode_io.save(root / "val.json.gz", generate(["studio"], GenerateConfig(split="val_seen", n=1, seed=1)),
                          "val_seen")
    assert main(["policy", "init", "--config", "tiny", "--out", str(root / "tiny")]) == 0
    return root, train, val


def test_every_variant_per_seed_with_t_tests(files):
    root, train, val = files
    out = root / "exp"
    argv = ["experiment", "predicted-masks", "--policy", str(root / "tiny"), "--segmenter", "embedded",
            "--train-episodes", str(train), "--episodes", str(val), "--seeds", "2", "--finetune-steps", "4",
            "--envs", "1", "--eval-n", "1", "--max-steps", "4", "--image-size", "64x112",
            "--train-arg=--in-process", "--train-arg=--rollout-steps=4", "--out", str(out)]
    assert main(argv) == 0
    results = json.loads((out / "results.json").read_text())
    assert list(results["per_seed"]) == ["uncalibrated", "calibrated", "fine-tuned", "fine-tuned+lighting"]
    for seeds in results["per_seed"].values():
        assert len(seeds) == 2
        for s in seeds:  # a rate is undefined (null) when its denominator is empty (e.g. no frame showed the goal)
            assert all(s[k] is None or 0.0 <= s[k] <= 1.0 for k in ("sr", "fpr", "fnr"))
    assert {r["pair"] for r in results["t_tests"]} == {
        "calibrated>uncalibrated", "fine-tuned>calibrated", "fine-tuned+lighting>fine-tuned"}
    for name in ("ft-s0", "ft-s1", "ft-lighting-s0", "ft-lighting-s1"):
        metadata = json.loads((out / "runs" / name / "policy" / "metadata.json").read_text())
        assert metadata["algorithm"] == "ppo" and "embedded goal masks" in metadata["data"]
        assert metadata["init"] == str(root / "tiny")  # the policy it was fine-tuned from
    saved = json.loads((out / "runs" / "ft-lighting-s1" / "config.json").read_text())
    assert saved["lighting_seed"] == 1 and saved["init"] == str(root / "tiny")
    assert saved["policy_config"]["d_model"] == 32  # the --init network (tiny), not the default preset
    assert "| fine-tuned+lighting |" in (out / "table.md").read_text()


def test_a_rerun_reuses_matching_evaluations_and_redoes_changed_ones(files):
    root, train, val = files
    out = root / "exp-rerun"
    argv = ["experiment", "predicted-masks", "--policy", str(root / "tiny"), "--segmenter", "embedded",
            "--train-episodes", str(train), "--episodes", str(val), "--seeds", "1", "--eval-n", "1",
            "--image-size", "64x112", "--variants", "uncalibrated", "calibrated", "--out", str(out)]
    assert main([*argv, "--max-steps", "4"]) == 0
    records = sorted((out / "scores").glob("*.json"))
    assert len(records) == 2
    doc = json.loads(records[0].read_text())
    assert doc["settings"]["max_steps"] == 4 and len(doc["episodes"]) == 1
    doc["scores"]["sr"] = 0.123  # a reused record shows up as it is stored
    records[0].write_text(json.dumps(doc))
    assert main([*argv, "--max-steps", "4"]) == 0
    srs = [s[0]["sr"] for s in json.loads((out / "results.json").read_text())["per_seed"].values()]
    assert 0.123 in srs
    assert "NaN" not in (out / "results.json").read_text() and "NaN" not in records[0].read_text()  # strict JSON
    assert main([*argv, "--max-steps", "3", "--workers", "2"]) == 0  # changed settings: evaluated again
    redone = json.loads(records[0].read_text())
    assert redone["settings"]["max_steps"] == 3 and redone["scores"]["sr"] != 0.123
    assert redone["episodes"][0]["steps"] <= 3


def test_t_tests_are_undefined_without_spread_and_one_sided_otherwise():
    from ovnav.perception.robustness_experiment import t_tests

    def seeds(values):
        return [{"sr": v, "spl": v, "fpr": v, "fnr": v} for v in values]

    rows = {(r["pair"], r["metric"]): r["p_value"] for r in t_tests(
        {"uncalibrated": seeds([0.1, 0.1, 0.1]), "calibrated": seeds([0.1, 0.1, 0.1]),
         "fine-tuned": seeds([0.2, 0.3, 0.4])})}
    assert math.isnan(rows[("calibrated>uncalibrated", "sr")])  # deterministic variants: no test
    # pooled variance 0.005, t = 0.2 / sqrt(0.005 * 2/3) = 3.464 on 4 degrees of freedom
    assert rows[("fine-tuned>calibrated", "sr")] == pytest.approx(0.012861, abs=1e-6)
    assert rows[("fine-tuned>calibrated", "fpr")] == pytest.approx(1 - 0.012861, abs=1e-6)  # H1: lower
