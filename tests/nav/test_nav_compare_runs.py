"""'platform compare-runs': two recipes' runs on the same episodes, mean +- std and the tests across runs and
episodes, with records replayed at a STOP logit offset and an arrival STOP."""

import json
import math
import warnings

import pytest

from ovnav.cli import main
from ovnav.nav.metrics import EpisodeResult
from ovnav.nav.paired_tests import paired_t, unpaired_t


def _episode(i: int, success: bool, collisions: int, candidates=None) -> dict:
    return EpisodeResult(episode_id=f"ep-{i}", scene="s", category="vase", goal_text="vase", success=success,
                         spl=0.5 if success else 0.0, collisions=collisions, steps=500, path_m=4.0,
                         geodesic_distance_m=2.0, final_distance_m=0.1 if success else 3.0, seed=0, stopped=success,
                         goal_first_seen_step=10, stop_candidates=candidates).to_dict()


def _run(path, successes, collisions, candidates=None):
    episodes = [_episode(i, s, c, candidates) for i, (s, c) in enumerate(zip(successes, collisions))]
    path.write_text(json.dumps({"policy": str(path.stem), "sample": False, "episodes": episodes}))
    return str(path)


def test_unpaired_t_matches_the_closed_form_for_two_degrees_of_freedom():
    t = 0.5 / math.sqrt(0.03125)  # means 0.625 and 0.125, pooled variance 0.03125, 1/2 + 1/2 = 1
    assert unpaired_t([0.5, 0.75], [0.25, 0.0], "greater") == pytest.approx(0.5 - t / (2 * math.sqrt(2 + t * t)))
    assert unpaired_t([0.5, 0.75], [0.25, 0.0]) == pytest.approx(1 - t / math.sqrt(2 + t * t))
    t = 0.25 / math.sqrt(0.0625)  # b without variance: the pooled variance is half of a's 0.125
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert unpaired_t([0.25, 0.75], [0.25, 0.25], "greater") == pytest.approx(0.5 - t / (2 * math.sqrt(2 + t * t)))
    assert math.isnan(unpaired_t([0.5], [0.25, 0.0]))
    assert math.isnan(unpaired_t([0.5, 0.5], [0.25, 0.25]))


def test_recipes_are_summarised_per_run_and_tested_across_runs_and_episodes(tmp_path, capsys):
    a = [_run(tmp_path / "a1.json", [1, 1, 0, 0], [1, 2, 3, 4]), _run(tmp_path / "a2.json", [1, 1, 1, 0], [0, 2, 2, 4])]
    b = [_run(tmp_path / "b1.json", [1, 0, 0, 0], [5, 5, 3, 7]), _run(tmp_path / "b2.json", [0, 0, 0, 0], [6, 4, 4, 7])]
    out = tmp_path / "cmp.json"
    assert main(["compare-runs", "--a", *a, "--b", *b, "--names", "new", "old", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["episodes"] == 4 and doc["stop_offset"] is None
    new, old = doc["recipes"]["a"], doc["recipes"]["b"]
    assert [r["sr"] for r in new["runs"]] == [0.5, 0.75] and [r["sr"] for r in old["runs"]] == [0.25, 0.0]
    assert new["sr"]["mean"] == 0.625 and new["sr"]["std"] == pytest.approx(math.sqrt(0.03125))
    assert new["spl"]["mean"] == pytest.approx(0.3125) and old["collisions"]["mean"] == 5.125
    sr = doc["tests"]["sr"]
    assert sr["across_runs_p"] == pytest.approx(unpaired_t([0.5, 0.75], [0.25, 0.0], "greater"))
    assert sr["across_episodes_p"] == pytest.approx(paired_t([1.0, 1.0, 0.5, 0.0], [0.5, 0.0, 0.0, 0.0], "greater"))
    coll = doc["tests"]["collisions"]
    assert coll["alternative"] == "less"
    assert coll["across_runs_p"] == pytest.approx(unpaired_t([2.5, 2.0], [5.0, 5.25], "less"))
    printed = capsys.readouterr().out
    assert "new (2 runs)" in printed and "0.625 +- 0.177" in printed


def test_an_offset_scores_every_run_as_if_its_stop_logit_were_raised(tmp_path, capsys):
    timed_out_at_the_goal = [[0, 3.0, False, 0.0, 0, 4.0], [60, 0.7, True, 3.0, 2, 0.2]]
    a = [_run(tmp_path / f"a{i}.json", [0, 0], [5, 5], timed_out_at_the_goal) for i in range(2)]
    b = [_run(tmp_path / f"b{i}.json", [0, 0], [5, 5], [[0, 3.0, False, 0.0, 0, 4.0]]) for i in range(2)]
    out = tmp_path / "cmp.json"
    assert main(["compare-runs", "--a", *a, "--b", *b, "--offset", "1", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["stop_offset"] == 1.0
    assert doc["recipes"]["a"]["sr"]["mean"] == 1.0 and doc["recipes"]["a"]["collisions"]["mean"] == 2.0
    assert doc["recipes"]["b"]["sr"]["mean"] == 0.0
    assert "STOP logit offset 1" in capsys.readouterr().out


def test_records_that_cannot_be_compared_are_named(tmp_path, capsys):
    a = _run(tmp_path / "a.json", [1, 0], [1, 1])
    b = _run(tmp_path / "b.json", [1, 0, 0], [1, 1, 1])
    c = _run(tmp_path / "c.json", [0, 1], [1, 1])
    for argv, message in ((["--a", a, "--b", b], "b.json and " + a + " were not evaluated on the same episodes"),
                          (["--a", a, "--b", c, "--offset", "1"], "a.json: episodes[0] has no STOP margins"),
                          (["--a", a, "--b", a], "a.json is given for both recipes"),
                          (["--a", a, "--b", c, "--offset", "-1"], "offsets >= 0")):
        assert main(["compare-runs", *argv]) == 2
        assert message in capsys.readouterr().err


def test_the_arrival_stop_scores_every_run_as_if_the_rule_were_set(tmp_path, capsys):
    never_stops = [[0, 3.0, False, 0.0, 0, 4.0]]
    a_runs, b_runs = [], []
    for i in range(2):
        episodes = [{**_episode(0, False, 5, never_stops), "arrival_candidates": [[40, 0.8, True, 2.5, 3, 0.1]]}]
        (tmp_path / f"a{i}.json").write_text(json.dumps({"policy": "a", "sample": False, "episodes": episodes}))
        a_runs.append(str(tmp_path / f"a{i}.json"))
        b_runs.append(_run(tmp_path / f"b{i}.json", [0], [5], never_stops))
    out = tmp_path / "cmp.json"
    assert main(["compare-runs", "--a", *a_runs, "--b", *b_runs, "--offset", "0", "--arrival-m", "1",
                 "--json", str(out)]) == 2  # B's records have no arrival candidates
    assert "no arrival candidates" in capsys.readouterr().err
    assert main(["compare-runs", "--a", *a_runs, "--b", *a_runs[:1], "--arrival-m", "1"]) == 2
    assert "together with --offset" in capsys.readouterr().err
    for i, path in enumerate(b_runs):
        doc = json.loads((tmp_path / f"b{i}.json").read_text())
        doc["episodes"][0]["arrival_candidates"] = [[70, 1.5, False, 4.0, 4, 2.0]]
        (tmp_path / f"b{i}.json").write_text(json.dumps(doc))
    assert main(["compare-runs", "--a", *a_runs, "--b", *b_runs, "--offset", "0", "--arrival-m", "1",
                 "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["arrival_m"] == 1.0
    assert doc["recipes"]["a"]["sr"]["mean"] == 1.0 and doc["recipes"]["a"]["collisions"]["mean"] == 3.0
    assert doc["recipes"]["b"]["sr"]["mean"] == 0.0  # 1.5 m from what it saw: the rule does not fire
    assert "arrival STOP 1 m" in capsys.readouterr().out
