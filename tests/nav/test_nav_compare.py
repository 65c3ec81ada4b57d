"""'platform compare': exact McNemar and paired-t values, and the pairing of two eval records."""

import json
import math

import pytest

from ovnav.cli import main
from ovnav.nav.paired_tests import mcnemar_exact, paired_t


def test_mcnemar_exact_values():
    assert mcnemar_exact(6, 4, "greater") == pytest.approx(386 / 1024)  # P(X >= 6), X ~ Bin(10, 1/2)
    assert mcnemar_exact(9, 3, "greater") == pytest.approx(299 / 4096)
    assert mcnemar_exact(4, 6, "less") == pytest.approx(386 / 1024)
    assert mcnemar_exact(6, 4, "two-sided") == pytest.approx(2 * 386 / 1024)
    assert mcnemar_exact(0, 0) == 1.0
    with pytest.raises(ValueError, match="alternative"):
        mcnemar_exact(1, 2, "bigger")


def test_paired_t_matches_the_closed_form_for_two_degrees_of_freedom():
    t = 2.0 / (1.0 / math.sqrt(3.0))  # differences 1, 2, 3: mean 2, sd 1
    assert paired_t([2, 3, 4], [1, 1, 1]) == pytest.approx(1.0 - t / math.sqrt(2.0 + t * t))
    assert paired_t([2, 3, 4], [1, 1, 1], "greater") == pytest.approx((1.0 - t / math.sqrt(2.0 + t * t)) / 2)
    assert math.isnan(paired_t([1, 2, 3], [0, 1, 2]))  # every difference the same
    assert math.isnan(paired_t([1.0], [0.0]))
    with pytest.raises(ValueError, match="equal 1-D shapes"):
        paired_t([1, 2], [1, 2, 3])


def _record(path, rows):
    episodes = [{"episode_id": f"ep-{i}", "seed": 0, "success": s, "spl": spl, "collisions": c, "stopped": stop,
                 "goal_first_seen_step": seen}
                for i, (s, spl, c, stop, seen) in enumerate(rows)]
    path.write_text(json.dumps({"episodes": episodes}))
    return path


def test_compare_pairs_episodes_and_writes_the_tests(tmp_path, capsys):
    a = _record(tmp_path / "a.json", [(True, 0.8, 0, True, 2), (True, 0.5, 1, True, 0), (True, 0.6, 2, True, 5),
                                      (False, 0.0, 9, False, None)])
    b = _record(tmp_path / "b.json", [(True, 0.7, 3, True, 2), (False, 0.0, 4, True, 0), (False, 0.0, 8, False, 3),
                                      (False, 0.0, 9, False, None)])
    out = tmp_path / "cmp.json"
    assert main(["compare", str(a), str(b), "--names", "new", "old", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["episodes"] == 4
    assert (doc["sr"]["a"], doc["sr"]["b"], doc["sr"]["only_a"], doc["sr"]["only_b"], doc["sr"]["both"]) == (
        0.75, 0.25, 2, 0, 1)
    assert doc["sr"]["mcnemar_p"] == pytest.approx(0.25)
    assert doc["spl"]["paired_t_p"] == pytest.approx(paired_t([0.8, 0.5, 0.6, 0.0], [0.7, 0.0, 0.0, 0.0]))
    assert doc["collisions"]["a"] == 3.0 and doc["collisions"]["b"] == 6.0
    assert doc["outcomes"]["b"] == {"success": 1, "stopped_outside_radius": 1, "timed_out_after_seeing_goal": 1,
                                    "timed_out_goal_never_seen": 1}
    printed = capsys.readouterr().out
    assert "only new 2, only old 0, p = 0.25" in printed


def test_compare_refuses_records_of_different_episodes(tmp_path, capsys):
    a = _record(tmp_path / "a.json", [(True, 0.8, 0, True, 2), (True, 0.5, 1, True, 0)])
    b = _record(tmp_path / "b.json", [(True, 0.8, 0, True, 2)])
    assert main(["compare", str(a), str(b)]) == 2
    err = capsys.readouterr().err
    assert "not evaluated on the same episodes" in err and "ep-1 seed 0" in err
    assert main(["compare", str(a), str(tmp_path / "missing.json")]) == 2
    assert "missing.json: no such file" in capsys.readouterr().err
    (tmp_path / "broken.json").write_text("{")
    assert main(["compare", str(a), str(tmp_path / "broken.json")]) == 2
    assert "broken.json: not valid JSON" in capsys.readouterr().err
