"""The arrival STOP in the simulator: the goal memory places what the camera sees of the goal on the object, a
checkpoint with the rule STOPs where the replay of its greedy run without it said, and the sweep scores it."""

import json
import math

import numpy as np
import pytest

from ovnav.cli import main
from ovnav.errors import UserError
from ovnav.nav.metrics import EpisodeResult
from ovnav.nav.stop_offset import at_offset, parse_arrivals
from stop_replay import check_eval_matches


def _result(stop_rows, arrival_rows, **fields) -> EpisodeResult:
    values = dict(episode_id="e0", scene="s", category="vase", goal_text="vase", success=False, spl=0.0,
                  collisions=7, steps=500, path_m=20.0, geodesic_distance_m=2.0, final_distance_m=3.0, seed=0,
                  stopped=False, closest_distance_m=0.0, goal_first_seen_step=40, stop_candidates=stop_rows,
                  arrival_candidates=arrival_rows)
    values.update(fields)
    return EpisodeResult(**values)


def test_the_earlier_of_the_raised_logit_and_the_arrival_stop_ends_the_episode():
    stop_rows = [[0, 3.0, False, 0.0, 0, 4.0], [60, 0.7, True, 3.0, 2, 0.2]]
    arrival_rows = [[20, 2.5, False, 1.5, 1, 2.0], [45, 0.8, True, 2.5, 2, 0.1]]
    recorded = _result(stop_rows, arrival_rows)
    assert at_offset(recorded, 0.5, 0.5) == recorded  # neither fires
    arrived = at_offset(recorded, 1.0, 1.0)  # the arrival STOP at step 45 comes before the logit's at 60
    assert (arrived.success, arrived.steps, arrived.path_m, arrived.final_distance_m) == (True, 46, 2.5, 0.1)
    assert at_offset(recorded, 1.0).steps == 61
    assert at_offset(recorded, 1.0, 3.0).steps == 21  # too far out: a STOP short of the goal
    record = json.loads(json.dumps(recorded.to_dict()))
    assert EpisodeResult.from_dict(record).arrival_candidates == arrival_rows
    with pytest.raises(UserError, match="no arrival candidates"):
        at_offset(_result(stop_rows, None), 0.0, 1.0)
    assert parse_arrivals("none,0.9,1") == (None, 0.9, 1.0)
    with pytest.raises(UserError, match="not a distance"):
        parse_arrivals("0")


def test_what_the_camera_sees_of_the_vase_is_remembered_on_the_vase(two_rooms_episodes):
    from ovnav.nav.env import EnvConfig, ObjectNavEnv
    from ovnav.nav.evaluate import TeacherPolicy
    from ovnav.policy.goal_memory import GoalMemory

    path, episodes = two_rooms_episodes
    vase = next(e for e in episodes if e.goal_set.category == "vase")
    env = ObjectNavEnv(EnvConfig(episodes=str(path), image_size_px=(90, 160)))
    teacher = TeacherPolicy("shortest-path", 0)
    obs, _ = env.reset(seed=0, options={"episode_id": vase.episode_id})
    teacher.reset(0)
    memory = GoalMemory(42.0)
    done, distance_m = False, math.inf
    while not done:
        distance_m = memory.observe(obs["depth_m"], obs["goal_mask"], float(obs["odom.x_m"]), float(obs["odom.y_m"]),
                                    float(obs["odom.yaw_rad"]))
        obs, _, terminated, truncated, info = env.step(teacher.act(obs, env))
        done = terminated or truncated
    assert info["success"]
    points = memory.cells * 0.05
    assert len(points) >= 10
    # the vase is a cylinder of radius 0.15 m about (2.4, -1.5), seen from above its top: every point lies on its
    # footprint (side or top), to the 5 cm grid
    off_axis_m = np.hypot(points[:, 0] - 2.4, points[:, 1] - (-1.5))
    assert off_axis_m.max() < 0.15 + 0.05
    x, y = float(obs["odom.x_m"]), float(obs["odom.y_m"])
    assert distance_m == pytest.approx(math.hypot(x - 2.4, y + 1.5) - 0.15, abs=0.1)


def test_a_checkpoint_with_the_arrival_stop_ends_its_episodes_where_the_sweep_said(two_rooms_episodes, tmp_path,
                                                                                    capsys):
    import torch

    from ovnav.policy.checkpoint import save_checkpoint
    from ovnav.policy.model import build_policy

    path, _ = two_rooms_episodes
    torch.manual_seed(0)
    network = build_policy("tiny")
    with torch.no_grad():  # it only ever turns left: it looks round its room from the start
        network.actor.weight.zero_()
        network.actor.bias.copy_(torch.tensor([0.0, 0.0, 1.0, 0.0]))
    base = save_checkpoint(tmp_path / "base", network)
    recorded = tmp_path / "margins.json"
    assert main(["eval", "--policy", str(base), "--episodes", str(path), "--n", "6", "--max-steps", "60",
                 "--stop-margins", "--stop-offsets", "0", "--arrival-stops", "none,2", "--json", str(recorded),
                 "--pictures", "0", "--quiet"]) == 0
    assert "arrival m" in capsys.readouterr().out
    results = [EpisodeResult.from_dict(e) for e in json.loads(recorded.read_text())["episodes"]]
    nearest = sorted({rows[-1][1] for rows in (r.arrival_candidates for r in results) if rows})
    assert len(nearest) >= 2, nearest
    arrival_m = (nearest[0] + nearest[1]) / 2  # one episode comes that close to the goal it saw, another does not
    expected = [at_offset(r, 0.0, arrival_m) for r in results]
    assert sum(e.steps < r.steps for e, r in zip(expected, results)) == 1
    ruled = tmp_path / "ruled"
    assert main(["policy", "stop-offset", str(base), "--offset", "0", "--arrival-stop-m", str(arrival_m),
                 "--out", str(ruled)]) == 0
    assert json.loads((ruled / "config.json").read_text())["arrival_stop_m"] == pytest.approx(arrival_m)
    check_eval_matches(ruled, path, 6, 60, expected, tmp_path / "ruled.json")
    capsys.readouterr()
    assert main(["policy", "stop-offset", str(ruled), "--offset", "1", "--out", str(tmp_path / "kept")]) == 0
    assert json.loads((tmp_path / "kept" / "config.json").read_text())["arrival_stop_m"] == pytest.approx(arrival_m)
    from ovnav.hal.policies import takes_depth

    assert takes_depth(str(ruled)) and not takes_depth(str(base))
    assert main(["policy", "stop-offset", str(ruled), "--offset", "0", "--arrival-stop-m", "none",
                 "--out", str(tmp_path / "off")]) == 0
    assert json.loads((tmp_path / "off" / "config.json").read_text())["arrival_stop_m"] is None
    with pytest.raises(SystemExit):
        main(["policy", "stop-offset", str(ruled), "--offset", "0", "--arrival-stop-m", "-1",
              "--out", str(tmp_path / "bad")])
    assert "must be > 0" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()
    _check_off_on_predicted_masks(ruled, path, results)


def _check_off_on_predicted_masks(ruled, episodes_path, without_rule: list[EpisodeResult]) -> None:
    """On a segmenter's masks the checkpoint runs as if it had no arrival STOP (its episodes end as the run without
    the rule did), while ``NavigationPolicy`` on the simulator's masks keeps it."""
    from ovnav.nav.env import EnvConfig
    from ovnav.nav.episodes import load
    from ovnav.nav.evaluate import evaluate
    from ovnav.policy.navigator import NavigationPolicy

    config = EnvConfig(episodes=str(episodes_path), max_steps=60)
    run = evaluate(config, load(episodes_path)[:6], str(ruled), [0], predicted_masks=True)
    assert [(r.steps, r.stopped) for r in run.results] == [(r.steps, r.stopped) for r in without_rule]
    assert NavigationPolicy(ruled, predicted_masks=True).arrival_stop_m is None
    assert NavigationPolicy(ruled).arrival_stop_m == pytest.approx(json.loads((ruled / "config.json").read_text())
                                                                   ["arrival_stop_m"])
