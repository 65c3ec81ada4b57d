"""Per-category confidence thresholds: choosing them on a calibration split, saving and loading them.

The paper (appendix D) tunes one YOLOE confidence threshold per category and finds most optima
between 0.1 and 0.3; it appears to tune on the evaluation split. Here thresholds are chosen on a
separate calibration split and saved beside the segmenter as JSON::

    {"format": "ovnav-segmenter-thresholds", "version": 1, "segmenter": "embedded",
     "default": 0.3, "thresholds": {"chair": 0.2, ...}, "grid": [...], "criterion": "...",
     "calibration": {...how and on what it was chosen...}}

Criterion: for each category, the grid value that maximises the frame accuracy
(TP + TN) / frames of the appendix H.2 outcomes on that category's calibration frames (every FP and
FN costs the same, a low-IoU prediction on a goal frame counts as FP). Ties go to the grid value
nearest the segmenter's default; a category with fewer than ``min_frames`` frames keeps the default.
"""

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np


from ovnav.atomic_io import write_text_atomic
from ovnav.errors import UserError
from ovnav.perception.metrics import SegCounts, frame_outcome

FORMAT_NAME = "ovnav-segmenter-thresholds"
FORMAT_VERSION = 1
THRESHOLD_GRID: tuple[float, ...] = (0.01, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)
CRITERION = "max frame accuracy (TP+TN)/frames of the H.2 outcomes; ties -> nearest the default"


@dataclass(frozen=True)
class CalibrationFrame:
    """One calibration sample: the segmenter's confidence for a goal and the GT goal mask."""

    category: str
    """The vocabulary entry the goal was matched to."""
    confidence: np.ndarray
    """(H, W) float32: the segmenter's per-pixel confidence for the goal."""
    gt_mask: np.ndarray
    """(H, W) bool."""


MaskAt = Callable[[np.ndarray, float], np.ndarray]


def plain_mask_at(confidence: np.ndarray, threshold: float) -> np.ndarray:
    """The mask of pixels whose confidence reaches ``threshold``."""
    return confidence >= threshold


def counts_at(frames: list[CalibrationFrame], threshold: float, mask_at: MaskAt = plain_mask_at) -> SegCounts:
    """H.2 outcome counts of ``frames`` when thresholded at ``threshold``."""
    counts = SegCounts()
    for frame in frames:
        counts.add(*frame_outcome(mask_at(frame.confidence, threshold), frame.gt_mask))
    return counts


def _accuracy(counts: SegCounts) -> float:
    return (counts.tp + counts.tn) / counts.frames if counts.frames else 0.0


def choose_threshold(
    frames: list[CalibrationFrame],
    default: float,
    grid: tuple[float, ...] = THRESHOLD_GRID,
    mask_at: MaskAt = plain_mask_at,
) -> float:
    """The grid value with the best frame accuracy on ``frames`` (ties: nearest ``default``)."""
    if not grid:
        raise ValueError("the threshold grid is empty")
    scored = [(_accuracy(counts_at(frames, t, mask_at)), -abs(t - default), t) for t in grid]
    return max(scored)[2]


def calibrate(
    frames: list[CalibrationFrame],
    default: float,
    grid: tuple[float, ...] = THRESHOLD_GRID,
    mask_at: MaskAt = plain_mask_at,
    min_frames: int = 5,
) -> dict[str, float]:
    """One threshold per category present in ``frames`` (categories with < ``min_frames`` keep ``default``)."""
    by_category: dict[str, list[CalibrationFrame]] = {}
    for frame in frames:
        by_category.setdefault(frame.category, []).append(frame)
    return {
        category: choose_threshold(group, default, grid, mask_at) if len(group) >= min_frames else default
        for category, group in sorted(by_category.items())
    }


def report(
    frames: list[CalibrationFrame], thresholds: dict[str, float], default: float, mask_at: MaskAt = plain_mask_at
) -> dict:
    """Before (``default`` everywhere) and after (per-category thresholds) H.2 metrics of ``frames``."""
    before, after = SegCounts(), SegCounts()
    per_category = {}
    for category in sorted({f.category for f in frames}):
        group = [f for f in frames if f.category == category]
        b = counts_at(group, default, mask_at)
        a = counts_at(group, thresholds.get(category, default), mask_at)
        before.merge(b)
        after.merge(a)
        per_category[category] = {
            "threshold": thresholds.get(category, default), "before": b.summary(), "after": a.summary()
        }
    return {"before": before.summary(), "after": after.summary(), "per_category": per_category}


def default_thresholds_path(segmenter: str, weights: str | Path | None = None) -> Path:
    """``thresholds.json`` beside the weights: ``weights`` (a folder, or a file's folder), else the shipped ones'."""
    from ovnav.perception.segmenter import segmenter_dir

    if weights is None:
        return segmenter_dir(segmenter) / "thresholds.json"
    weights = Path(weights)
    return (weights if weights.is_dir() else weights.parent) / "thresholds.json"


def save_thresholds(
    path: str | Path, segmenter: str, default: float, thresholds: dict[str, float], calibration: dict
) -> Path:
    """Write the thresholds JSON atomically (temp file then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {
        "format": FORMAT_NAME, "version": FORMAT_VERSION, "segmenter": segmenter, "default": default,
        "thresholds": dict(sorted(thresholds.items())), "grid": list(THRESHOLD_GRID), "criterion": CRITERION,
        "calibration": calibration,
    }
    write_text_atomic(path, json.dumps(doc, indent=2, default=float) + "\n")
    return path


UNCALIBRATED = "none"
"""The thresholds 'path' that means: no per-category calibration (``--segmenter-thresholds none``)."""


def load_thresholds(segmenter: str, path: str | Path | None, default: float, weights: str | Path | None = None):
    """The ``Thresholds`` of ``path`` (or the file beside the weights when it exists, see
    ``default_thresholds_path``; else uncalibrated). ``path`` ``"none"`` asks for the uncalibrated
    segmenter (``default`` for every category)."""
    from ovnav.perception.segmenter import Thresholds

    if path is not None and str(path).lower() == UNCALIBRATED:
        return Thresholds(default, {})
    if path is None:
        path = default_thresholds_path(segmenter, weights)
        if not path.is_file():
            return Thresholds(default, {})
    path = Path(path)
    if not path.is_file():
        raise UserError(f"no thresholds file at {path}; run 'platform calibrate --segmenter {segmenter}' first")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as err:
        raise UserError(f"{path}: not valid JSON ({err}); recreate it with 'platform calibrate'") from err
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        raise UserError(f"{path}: not an {FORMAT_NAME} file (field 'format'); recreate it with 'platform calibrate'")
    if doc.get("segmenter") != segmenter:
        raise UserError(
            f"{path}: thresholds were calibrated for segmenter {doc.get('segmenter')!r}, not {segmenter!r}; "
            f"pass the file calibrated for {segmenter!r}"
        )
    try:
        per_category = {str(k): float(v) for k, v in doc["thresholds"].items()}
        return Thresholds(float(doc["default"]), per_category)
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise UserError(f"{path}: fields 'default' and 'thresholds' must be a number and a name->number map") from err
