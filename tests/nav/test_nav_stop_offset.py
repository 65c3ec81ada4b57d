"""STOP logit offsets: the kept candidate steps, the exact replay of an episode's end, and a real check that a
checkpoint with the offset set does what the sweep of its greedy run said it would."""

import json
import math

import numpy as np
import pytest

from ovnav.cli import main
from ovnav.console import to_json
from ovnav.errors import UserError
from ovnav.nav.metrics import EpisodeResult, distance_bin
from ovnav.nav.stop_offset import StopCandidates, at_offset, parse_offsets, stop_margin, sweep
from stop_replay import check_eval_matches


def _result(candidates, **fields) -> EpisodeResult:
    values = dict(episode_id="e0", scene="s", category="vase", goal_text="vase", success=False, spl=0.0,
                  collisions=7, steps=500, path_m=20.0, geodesic_distance_m=2.0, final_distance_m=3.0, seed=0,
                  stopped=False, closest_distance_m=0.0, goal_first_seen_step=40, stop_candidates=candidates)
    values.update(fields)
    return EpisodeResult(**values)


def test_stop_margin_is_the_log_probability_gap_to_the_best_other_action():
    assert stop_margin(np.array([0.1, 0.6, 0.2, 0.1])) == pytest.approx(math.log(6.0))
    assert stop_margin(np.array([0.5, 0.25, 0.25, 0.0])) == pytest.approx(-math.log(2.0))


def test_candidates_keep_only_the_steps_that_set_a_new_lowest_margin():
    kept = StopCandidates()
    for step, margin in enumerate([3.0, 3.5, 2.0, 2.0, 2.5, 0.7, 1.0]):
        kept.observe(step, margin, step == 5, 0.25 * step, step // 2, 4.0 - 0.5 * step)
    assert [row[:3] for row in kept.rows] == [[0, 3.0, False], [2, 2.0, False], [5, 0.7, True]]
    assert kept.rows[2][3:] == [1.25, 2, 1.5]


def test_an_offset_ends_the_episode_with_a_stop_at_the_first_candidate_it_reaches():
    rows = [[0, 3.0, False, 0.0, 0, 4.0], [30, 2.0, False, 5.0, 1, 2.5], [60, 0.7, True, 3.0, 2, 0.2]]
    recorded = _result(rows)
    assert at_offset(recorded, 0.5) == recorded  # below every margin: the recorded episode
    near = at_offset(recorded, 1.0)
    assert (near.success, near.stopped, near.steps, near.collisions) == (True, True, 61, 2)
    assert near.spl == pytest.approx(2.0 / 3.0) and near.path_m == 3.0 and near.final_distance_m == 0.2
    assert near.goal_first_seen_step == 40
    early = at_offset(recorded, 2.0)  # a tie goes to STOP, as the argmax does
    assert (early.success, early.spl, early.steps, early.stopped, early.goal_first_seen_step) == (False, 0.0, 31,
                                                                                                True, None)
    swept = sweep([recorded, _result(rows, episode_id="e1", goal_first_seen_step=None)], (0.0, 1.0, 2.0))
    assert [r["sr"] for r in swept] == [0.0, 1.0, 0.0]
    first = swept[0]["outcomes"]
    assert first["timed_out_after_seeing_goal"] == 1 and first["timed_out_goal_never_seen"] == 1
    assert swept[2]["outcomes"]["stopped_outside_radius"] == 2
    assert [r["per_distance"][distance_bin(recorded.geodesic_distance_m)]["sr"] for r in swept] == [0.0, 1.0, 0.0]
    stopped = _result(rows[:2] + [[60, -0.3, True, 3.0, 2, 0.2]], success=True, spl=2.0 / 3.0, steps=61,
                      stopped=True, path_m=3.0, collisions=2, final_distance_m=0.2, closest_distance_m=0.1)
    assert at_offset(stopped, 1.0) == stopped  # its own STOP: the record, closest distance and all
    assert at_offset(stopped, 2.0).steps == 31
    with pytest.raises(UserError, match="offsets >= 0"):
        at_offset(recorded, -0.1)
    with pytest.raises(UserError, match="--stop-margins"):
        at_offset(_result(None), 1.0)
    assert parse_offsets("0,0.5,2") == (0.0, 0.5, 2.0)
    with pytest.raises(UserError, match="finite offset"):
        parse_offsets("0,-1")


def test_a_candidate_off_the_navigable_grid_survives_the_json_record():
    # the robot squeezed where the grid does not reach: its distance is inf, which the JSON record writes as null
    rows = [[0, 3.0, False, 0.0, 0, 4.0], [52, 1.2, False, 4.2, 4, math.inf]]
    record = json.loads(to_json(_result(rows, final_distance_m=math.inf).to_dict()))
    assert record["stop_candidates"][1][5] is None and record["final_distance_m"] is None
    loaded = EpisodeResult.from_dict(record)
    assert loaded.stop_candidates[1][5] == math.inf and loaded.final_distance_m == math.inf
    stopped = at_offset(loaded, 1.5)
    assert (stopped.stopped, stopped.success, stopped.steps, stopped.final_distance_m) == (True, False, 53, math.inf)
    assert sweep([loaded], (0.0, 1.5))[1]["outcomes"]["stopped_outside_radius"] == 1


def test_a_checkpoint_with_the_offset_set_ends_its_episodes_where_the_sweep_said(two_rooms_episodes, tmp_path,
                                                                                   capsys):
    import torch

    from ovnav.policy.checkpoint import save_checkpoint
    from ovnav.policy.model import build_policy, with_stop_logit_offset

    path, _ = two_rooms_episodes
    torch.manual_seed(0)
    base = save_checkpoint(tmp_path / "base", with_stop_logit_offset(build_policy("tiny"), -0.05))  # STOP rarely wins
    recorded = tmp_path / "margins.json"
    assert main(["eval", "--policy", str(base), "--episodes", str(path), "--n", "2", "--max-steps", "40",
                 "--stop-margins", "--stop-offsets", "0,0.04", "--json", str(recorded), "--pictures", "0",
                 "--quiet"]) == 0
    assert "with STOP's logit raised" in capsys.readouterr().out
    doc = json.loads(recorded.read_text())
    results = [EpisodeResult.from_dict(e) for e in doc["episodes"]]
    rows = max((r.stop_candidates for r in results), key=len)
    assert len(rows) >= 3, rows
    offset = (rows[1][1] + rows[2][1]) / 2  # between two candidates: that episode STOPs at rows[2]'s step
    expected = [at_offset(r, offset) for r in results]
    assert any(e.steps < r.steps for e, r in zip(expected, results))
    raised = tmp_path / "raised"
    assert main(["policy", "stop-offset", str(base), "--offset", str(-0.05 + offset), "--out", str(raised)]) == 0
    assert json.loads((raised / "config.json").read_text())["stop_logit_offset"] == pytest.approx(-0.05 + offset)
    assert json.loads((raised / "metadata.json").read_text())["stop_logit_offsets"][0]["previous"] == -0.05
    out = tmp_path / "raised.json"
    check_eval_matches(raised, path, 2, 40, expected, out)
    capsys.readouterr()
    pooled = tmp_path / "sweep.json"
    assert main(["stop-sweep", str(recorded), str(recorded), "--offsets", f"0,{offset}", "--json", str(pooled)]) == 0
    assert "4 episodes from 2 records" in capsys.readouterr().out
    rows = json.loads(pooled.read_text())["rows"]
    assert [r["offset"] for r in rows] == [0.0, offset]
    assert rows[1]["sr"] == pytest.approx(sum(e.success for e in expected) / 2)
    assert main(["stop-sweep", str(out)]) == 2
    assert "--stop-margins" in capsys.readouterr().err
    assert main(["eval", "--policy", "expert", "--episodes", str(path), "--n", "1", "--stop-margins", "--quiet"]) == 2
    assert "a teacher" in capsys.readouterr().err
