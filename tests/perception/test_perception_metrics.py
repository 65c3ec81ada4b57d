"""Appendix H.2 metrics on constructed masks: outcomes, FPR, FNR, mean IoU, per-category accumulation."""

import math

import numpy as np
import pytest

from ovnav.perception.metrics import SegMetrics, frame_outcome, iou


def _mask(rows: slice, cols: slice, shape=(10, 10)) -> np.ndarray:
    mask = np.zeros(shape, bool)
    mask[rows, cols] = True
    return mask


EMPTY = np.zeros((10, 10), bool)
GT = _mask(slice(0, 4), slice(0, 5))  # 20 pixels


def test_iou_exact_values():
    assert iou(GT, GT) == 1.0
    assert iou(EMPTY, EMPTY) == 1.0
    assert iou(GT, EMPTY) == 0.0
    half = _mask(slice(0, 2), slice(0, 5))  # 10 pixels inside GT
    assert iou(half, GT) == pytest.approx(10 / 20)
    shifted = _mask(slice(2, 6), slice(0, 5))  # overlap 10, union 30
    assert iou(shifted, GT) == pytest.approx(10 / 30)


def test_frame_outcomes_follow_h2():
    assert frame_outcome(EMPTY, EMPTY) == ("TN", None)
    assert frame_outcome(GT, GT) == ("TP", 1.0)
    # IoU exactly 0.5 is not above the threshold: a non-empty prediction -> FP
    assert frame_outcome(_mask(slice(0, 2), slice(0, 5)), GT) == ("FP", 0.5)
    # IoU just above 0.5 -> TP (11 of 20 pixels)
    eleven = GT.copy()
    eleven.flat[np.flatnonzero(GT)[11:]] = False
    outcome, value = frame_outcome(eleven, GT)
    assert outcome == "TP" and value == pytest.approx(11 / 20)
    # a prediction on a goal-free frame -> FP with IoU 0
    assert frame_outcome(GT, EMPTY) == ("FP", 0.0)
    # an empty prediction on a goal frame -> FN
    assert frame_outcome(EMPTY, GT) == ("FN", 0.0)


def test_rates_and_mean_iou_exact():
    metrics = SegMetrics()
    shifted = _mask(slice(2, 6), slice(0, 5))
    frames = [
        (GT, GT, "sofa"),            # TP, IoU 1
        (shifted, GT, "sofa"),       # FP, IoU 1/3
        (EMPTY, GT, "sofa"),         # FN, IoU 0
        (EMPTY, EMPTY, "sofa"),      # TN
        (EMPTY, EMPTY, "bed"),       # TN
        (GT, EMPTY, "bed"),          # FP, IoU 0
        (EMPTY, GT, "bed"),          # FN, IoU 0
    ]
    outcomes = [metrics.add(p, g, c) for p, g, c in frames]
    assert outcomes == ["TP", "FP", "FN", "TN", "TN", "FP", "FN"]
    total = metrics.total
    assert (total.tp, total.fp, total.tn, total.fn) == (1, 2, 2, 2)
    assert total.fpr == pytest.approx(2 / 4)
    assert total.fnr == pytest.approx(2 / 3)
    assert total.mean_iou == pytest.approx((1 + 1 / 3) / 5)
    sofa, bed = metrics.per_category["sofa"], metrics.per_category["bed"]
    assert (sofa.tp, sofa.fp, sofa.tn, sofa.fn) == (1, 1, 1, 1)
    assert sofa.fpr == pytest.approx(0.5) and sofa.fnr == pytest.approx(0.5)
    assert bed.fnr == 1.0 and bed.fpr == pytest.approx(0.5)
    summary = metrics.summary()
    assert summary["per_category"]["bed"]["fn"] == 1 and summary["frames"] == 7


def test_empty_accumulator_rates_are_nan_and_merge_adds():
    a, b = SegMetrics(), SegMetrics()
    assert math.isnan(a.total.fpr) and math.isnan(a.total.fnr) and math.isnan(a.total.mean_iou)
    a.add(GT, GT, "chair")
    b.add(EMPTY, GT, "chair")
    a.merge(b)
    assert a.per_category["chair"].fnr == pytest.approx(0.5)
    assert a.total.frames == 2


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match="differ in shape"):
        frame_outcome(np.zeros((4, 4), bool), np.zeros((4, 5), bool))
