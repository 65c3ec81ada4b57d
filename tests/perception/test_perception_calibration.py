"""Threshold calibration: the known best grid value is chosen; the thresholds file round-trips."""

import json

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.perception.calibration import (
    CalibrationFrame, calibrate, choose_threshold, counts_at, default_thresholds_path, load_thresholds, report,
    save_thresholds,
)
from ovnav.perception.segmenter import segmenter_dir

SHAPE = (12, 12)


def _frames(category: str, goal_score: float, clutter_score: float, goals: int = 6, empties: int = 6):
    """Goal frames whose object scores ``goal_score`` and goal-free frames with a blob scoring ``clutter_score``."""
    frames = []
    for i in range(goals):
        gt = np.zeros(SHAPE, bool)
        gt[2:8, 1 + i % 3:7 + i % 3] = True
        confidence = np.where(gt, goal_score, 0.0).astype(np.float32)
        frames.append(CalibrationFrame(category, confidence, gt))
    for i in range(empties):
        confidence = np.zeros(SHAPE, np.float32)
        confidence[6:10, i % 4:i % 4 + 3] = clutter_score
        frames.append(CalibrationFrame(category, confidence, np.zeros(SHAPE, bool)))
    return frames


def test_the_unique_best_threshold_is_chosen():
    # goal objects score 0.22 (found only at t <= 0.2), clutter scores 0.17 (rejected only at t >= 0.2)
    frames = _frames("sofa", goal_score=0.22, clutter_score=0.17)
    assert choose_threshold(frames, default=0.25) == 0.2
    at_best, at_default = counts_at(frames, 0.2), counts_at(frames, 0.25)
    assert (at_best.tp, at_best.tn, at_best.fp, at_best.fn) == (6, 6, 0, 0)
    assert (at_default.tp, at_default.fn) == (0, 6)


def test_ties_go_to_the_grid_value_nearest_the_default_and_small_categories_keep_it():
    frames = _frames("bed", goal_score=0.45, clutter_score=0.06)  # any t in 0.1 .. 0.45 is perfect
    assert choose_threshold(frames, default=0.25) == 0.25
    assert choose_threshold(frames, default=0.4) == 0.4
    few = _frames("lamp", goal_score=0.9, clutter_score=0.3, goals=2, empties=1)
    thresholds = calibrate(frames + _frames("sofa", 0.22, 0.17) + few, default=0.25, min_frames=5)
    assert thresholds == {"bed": 0.25, "lamp": 0.25, "sofa": 0.2}


def test_a_custom_mask_rule_is_swept():
    frames = _frames("sofa", goal_score=0.22, clutter_score=0.17)

    def never(confidence, threshold):
        return np.zeros(confidence.shape, bool)

    # with a rule that never predicts, every grid value ties: the default's neighbour wins
    assert choose_threshold(frames, default=0.3, mask_at=never) == 0.3


def test_report_before_and_after():
    frames = _frames("sofa", goal_score=0.22, clutter_score=0.17)
    result = report(frames, {"sofa": 0.2}, default=0.1)
    assert result["before"]["fp"] == 6 and result["before"]["fpr"] == 1.0
    assert result["after"]["fpr"] == 0.0 and result["after"]["fnr"] == 0.0
    assert result["per_category"]["sofa"]["threshold"] == 0.2


def test_thresholds_file_round_trip_and_errors(tmp_path):
    path = save_thresholds(tmp_path / "thresholds.json", "embedded", 0.4, {"sofa": 0.2}, {"frames": 12})
    loaded = load_thresholds("embedded", path, default=0.9)
    assert loaded.default == 0.4 and loaded.of("sofa") == 0.2 and loaded.of("bed") == 0.4 and loaded.of(None) == 0.4
    assert json.loads(path.read_text())["calibration"] == {"frames": 12}
    assert not list(tmp_path.glob("*.tmp"))
    with pytest.raises(UserError, match="calibrated for segmenter 'embedded'"):
        load_thresholds("yoloe", path, default=0.25)
    with pytest.raises(UserError, match="no thresholds file"):
        load_thresholds("embedded", tmp_path / "missing.json", default=0.4)
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(UserError, match="not valid JSON"):
        load_thresholds("embedded", tmp_path / "bad.json", default=0.4)


def test_the_default_thresholds_file_is_the_one_beside_the_weights(tmp_path):
    weights = tmp_path / "my_segmenter"
    weights.mkdir()
    (weights / "model.safetensors").write_bytes(b"")
    assert default_thresholds_path("embedded", weights) == weights / "thresholds.json"
    assert default_thresholds_path("yoloe", weights / "model.safetensors") == weights / "thresholds.json"
    assert default_thresholds_path("embedded") == segmenter_dir("embedded") / "thresholds.json"
    assert load_thresholds("embedded", None, default=0.3, weights=weights).per_category == {}
    save_thresholds(weights / "thresholds.json", "embedded", 0.3, {"sofa": 0.45}, {"frames": 8})
    assert load_thresholds("embedded", None, default=0.3, weights=weights).of("sofa") == 0.45
