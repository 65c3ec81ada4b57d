"""Segmentation metrics of the paper's appendix H.2: per-frame outcomes, FPR, FNR and mean IoU.

Each frame compares a predicted goal mask with the ground-truth goal mask:

- both empty -> TN;
- otherwise IoU > 0.5 -> TP;
- IoU <= 0.5 with a non-empty prediction -> FP (this includes a prediction on a goal-free frame);
- an empty prediction with a non-empty ground truth -> FN.

FPR = FP / (FP + TN), FNR = FN / (FN + TP). Mean IoU averages the per-frame IoU over the frames whose
ground truth or prediction is non-empty (a TN frame has no IoU).
"""

from dataclasses import dataclass, field

import numpy as np

IOU_THRESHOLD = 0.5
OUTCOMES = ("TP", "FP", "TN", "FN")


def iou(pred: np.ndarray, gt: np.ndarray) -> float:
    """Intersection over union of two (H, W) boolean masks; 1.0 when both are empty."""
    pred, gt = _as_bool(pred), _as_bool(gt)
    union = int(np.count_nonzero(pred | gt))
    if union == 0:
        return 1.0
    return int(np.count_nonzero(pred & gt)) / union


def frame_outcome(pred: np.ndarray, gt: np.ndarray) -> tuple[str, float | None]:
    """``(outcome, iou)`` of one frame: outcome is TP, FP, TN or FN; iou is None for TN."""
    pred, gt = _as_bool(pred), _as_bool(gt)
    if pred.shape != gt.shape:
        raise ValueError(f"predicted mask {pred.shape} and ground-truth mask {gt.shape} differ in shape")
    pred_any, gt_any = bool(pred.any()), bool(gt.any())
    if not pred_any and not gt_any:
        return "TN", None
    value = iou(pred, gt)
    if value > IOU_THRESHOLD:
        return "TP", value
    if pred_any:
        return "FP", value
    return "FN", value


def _as_bool(mask: np.ndarray) -> np.ndarray:
    mask = np.asarray(mask)
    if mask.ndim != 2:
        raise ValueError(f"a mask must be (H, W), got shape {mask.shape}")
    return mask.astype(bool, copy=False)


def _rate(numerator: int, denominator: int) -> float:
    return numerator / denominator if denominator else float("nan")


@dataclass
class SegCounts:
    """Outcome counts and the IoU sum of a set of frames."""

    tp: int = 0
    fp: int = 0
    tn: int = 0
    fn: int = 0
    iou_sum: float = 0.0
    iou_frames: int = 0

    def add(self, outcome: str, iou_value: float | None) -> None:
        if outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {OUTCOMES}, not {outcome!r}")
        setattr(self, outcome.lower(), getattr(self, outcome.lower()) + 1)
        if iou_value is not None:
            self.iou_sum += iou_value
            self.iou_frames += 1

    def merge(self, other: "SegCounts") -> None:
        for name in ("tp", "fp", "tn", "fn", "iou_sum", "iou_frames"):
            setattr(self, name, getattr(self, name) + getattr(other, name))

    @property
    def frames(self) -> int:
        return self.tp + self.fp + self.tn + self.fn

    @property
    def fpr(self) -> float:
        """FP / (FP + TN); NaN when there is no goal-free frame and no FP."""
        return _rate(self.fp, self.fp + self.tn)

    @property
    def fnr(self) -> float:
        """FN / (FN + TP); NaN when there is no FN and no TP."""
        return _rate(self.fn, self.fn + self.tp)

    @property
    def mean_iou(self) -> float:
        """Mean IoU over frames that are not TN; NaN when every frame is TN."""
        return _rate(self.iou_sum, self.iou_frames)

    def summary(self) -> dict:
        return {
            "frames": self.frames, "tp": self.tp, "fp": self.fp, "tn": self.tn, "fn": self.fn,
            "fpr": self.fpr, "fnr": self.fnr, "mean_iou": self.mean_iou,
        }


@dataclass
class SegMetrics:
    """Accumulates frame outcomes overall and per goal category."""

    total: SegCounts = field(default_factory=SegCounts)
    per_category: dict[str, SegCounts] = field(default_factory=dict)

    def add(self, pred: np.ndarray, gt: np.ndarray, category: str = "") -> str:
        """Score one frame, record it under ``category`` and return its outcome."""
        outcome, value = frame_outcome(pred, gt)
        self.record(outcome, value, category)
        return outcome

    def record(self, outcome: str, iou_value: float | None, category: str = "") -> None:
        """Count an already scored frame (``frame_outcome``'s result) under ``category``."""
        self.total.add(outcome, iou_value)
        self.per_category.setdefault(category, SegCounts()).add(outcome, iou_value)

    def merge(self, other: "SegMetrics") -> None:
        self.total.merge(other.total)
        for category, counts in other.per_category.items():
            self.per_category.setdefault(category, SegCounts()).merge(counts)

    def summary(self) -> dict:
        """Overall counts and rates plus ``per_category`` of the same (JSON-ready)."""
        return {
            **self.total.summary(),
            "per_category": {name: c.summary() for name, c in sorted(self.per_category.items())},
        }
