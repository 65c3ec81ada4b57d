"""Exact values of the metrics and of every reward term."""

import math

import numpy as np
import pytest

from ovnav.nav import metrics
from ovnav.nav.reward import RewardConfig, RewardTracker, mask_area_units


def test_spl_exact_values():
    assert metrics.spl(True, 4.0, 5.0) == pytest.approx(0.8)
    assert metrics.spl(True, 4.0, 3.0) == 1.0  # a path shorter than l_opt (grid rounding) caps at 1
    assert metrics.spl(False, 4.0, 4.0) == 0.0
    assert metrics.spl(True, 0.0, 0.0) == 1.0
    assert metrics.spl(True, 2.5, 10.0) == pytest.approx(0.25)


def test_success_radius_boundary():
    viewpoints = np.array([[1.0, 1.0], [5.0, 5.0]])
    assert metrics.is_success(True, (1.24, 1.0), viewpoints)
    assert not metrics.is_success(True, (1.26, 1.0), viewpoints)
    assert metrics.is_success(True, (1.0, 1.0 - 0.24), viewpoints)
    assert not metrics.is_success(True, (1.0 + 0.26 / math.sqrt(2), 1.0 + 0.26 / math.sqrt(2)), viewpoints)
    assert not metrics.is_success(False, (1.0, 1.0), viewpoints)  # only STOP can succeed


def test_reward_terms_exact():
    tracker = RewardTracker(RewardConfig())
    tracker.reset(distance_m=5.0, area_units=0.0)
    t = tracker.step(distance_m=4.75, area_units=0.0, collided=False, success=False)
    assert (t.slack, t.collision, t.success) == (-0.001, 0.0, 0.0)
    assert t.semantic_distance == pytest.approx(0.5 * 0.25)
    assert t.semantic_area == 0.0
    assert t.total == pytest.approx(-0.001 + 0.125)
    # blocked forward move: no progress, collision penalty
    t = tracker.step(distance_m=4.75, area_units=0.0, collided=True, success=False)
    assert t.collision == -0.003 and t.semantic_distance == 0.0
    assert t.total == pytest.approx(-0.004)
    # going back never punishes; d* stays at its minimum
    t = tracker.step(distance_m=6.0, area_units=0.0, collided=False, success=False)
    assert t.semantic_distance == 0.0 and tracker.best_distance_m == 4.75
    # returning to 5.0 is still no progress below d* = 4.75; 4.5 is 0.25 of progress
    assert tracker.step(5.0, 0.0, False, False).semantic_distance == 0.0
    assert tracker.step(4.5, 0.0, False, False).semantic_distance == pytest.approx(0.125)
    # area progress is s* = pixels at 640x360 / 1000, clipped to 1
    t = tracker.step(4.5, 0.4, False, False)
    assert t.semantic_area == pytest.approx(0.2)
    t = tracker.step(4.5, 3.0, False, False)
    assert t.semantic_area == pytest.approx(0.5)  # clip(2.6, 1) * 0.5
    assert tracker.step(4.5, 1.0, False, False).semantic_area == 0.0
    # a jump of more than 1 m clips
    assert tracker.step(2.0, 3.0, False, False).semantic_distance == pytest.approx(0.5)
    t = tracker.step(1.9, 3.0, False, True)
    assert t.success == 5.0
    assert t.total == pytest.approx(-0.001 + 5.0 + 0.05)


def test_semantic_reward_can_be_switched_off():
    tracker = RewardTracker(RewardConfig(semantic_weight=0.0))
    tracker.reset(3.0, 0.0)
    assert tracker.step(2.0, 2.0, False, False).total == pytest.approx(-0.001)


def test_mask_area_rescaled_to_640x360():
    assert mask_area_units(1000, 640, 360) == pytest.approx(1.0)
    assert mask_area_units(1000, 360, 640) == pytest.approx(1.0)
    # the same image fraction at a quarter of the pixels counts the same
    assert mask_area_units(250, 320, 180) == pytest.approx(1.0)


def test_summary_mean_std_over_seeds():
    def result(seed, success, spl_value, collisions, category="vase"):
        return metrics.EpisodeResult("e", "s", category, category, success, spl_value, collisions, 10, 1.0,
                                     1.0, 0.0, seed, True)
    results = [result(0, True, 1.0, 0), result(0, False, 0.0, 2), result(1, True, 0.5, 1), result(1, True, 0.5, 1,
                                                                                                   "fan")]
    s = metrics.summarise(results)
    assert s["sr"]["mean"] == pytest.approx(0.75)
    assert s["sr"]["std"] == pytest.approx(np.std([0.5, 1.0], ddof=1))
    assert s["spl"]["mean"] == pytest.approx(0.5)
    assert s["collisions"]["mean"] == pytest.approx(1.0)
    assert s["per_category"]["vase"]["sr"] == pytest.approx(2 / 3)
    assert s["per_category"]["fan"]["episodes"] == 1


def test_outcomes_split_failures_into_stopping_approach_and_search():
    def result(success, stopped, first_seen):
        return metrics.EpisodeResult("e", "s", "vase", "vase", success, 0.5 * success, 0, 10, 1.0, 1.0, 0.0, 0,
                                     stopped, closest_distance_m=0.1, goal_first_seen_step=first_seen)
    results = [result(True, True, 3), result(False, True, None), result(False, True, 4),
               result(False, False, 0), result(False, False, None), result(False, False, None)]
    assert [metrics.outcome(r.success, r.stopped, r.goal_first_seen_step) for r in results] == [
        "success", "stopped_outside_radius", "stopped_outside_radius", "timed_out_after_seeing_goal",
        "timed_out_goal_never_seen", "timed_out_goal_never_seen"]
    assert metrics.summarise(results)["outcomes"] == {
        "success": 1, "stopped_outside_radius": 2, "timed_out_after_seeing_goal": 1, "timed_out_goal_never_seen": 2}


def test_per_distance_bins_the_start_s_geodesic_distance():
    def result(geodesic_m, success, collisions):
        return metrics.EpisodeResult("e", "s", "vase", "vase", success, 0.5 * success, collisions, 10, 1.0,
                                     geodesic_m, 0.0, 0, True)
    assert [metrics.distance_bin(d) for d in (0.0, 1.99, 2.0, 7.99, 8.0, 30.0)] == [
        "0-2 m", "0-2 m", "2-4 m", "6-8 m", "8+ m", "8+ m"]
    results = [result(9.5, False, 4), result(1.0, True, 0), result(3.0, True, 2), result(2.5, False, 1),
               result(8.0, True, 0)]
    per_distance = metrics.summarise(results)["per_distance"]
    assert list(per_distance) == ["0-2 m", "2-4 m", "8+ m"]
    assert per_distance["2-4 m"] == {"sr": 0.5, "spl": 0.25, "collisions": 1.5, "episodes": 2}
    assert per_distance["8+ m"] == {"sr": 0.5, "spl": 0.25, "collisions": 2.0, "episodes": 2}
