"""The segmenter contract: an RGB image and a goal text -> the goal's binary mask with confidences.

Backends are chosen by a string through ``SEGMENTERS``, one explicit table of lazy imports:

- ``gt``: the simulator's ground truth (needs the renderer's per-pixel category ids; sim only);
- ``yoloe``: ultralytics YOLOE-v8-L-seg from a local weights file (the optional ``yoloe`` extra);
- ``embedded``: the platform's own small open-vocabulary segmenter, weights shipped under
  ``policies/segmenters/embedded/``.

Every backend applies a per-category confidence threshold (see ``calibration.py``): the goal text is
mapped to the nearest entry of the vocabulary by text embedding and that entry's threshold is used.
"""

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from ovnav.errors import UserError
from ovnav.paths import POLICIES_DIR
from ovnav.scenes import vocabulary

SEGMENTERS: dict[str, str] = {
    "gt": "ovnav.perception.gt_backend:GtSegmenter",
    "yoloe": "ovnav.perception.yoloe_backend:YoloeSegmenter",
    "embedded": "ovnav.perception.embedded_backend:EmbeddedSegmenter",
}

SEGMENTERS_DIR = POLICIES_DIR / "segmenters"


@dataclass(frozen=True)
class SegmentationResult:
    """What a segmenter returns for one image and one goal."""

    mask: np.ndarray
    """(H, W) bool: the goal's pixels after thresholding."""
    confidence: np.ndarray
    """(H, W) float32 in [0, 1]: per-pixel confidence (for instance backends the best score of an
    instance covering the pixel, 0 elsewhere)."""
    category: str | None
    """The vocabulary entry the goal was matched to (None when the goal matched nothing)."""
    threshold: float
    """The confidence threshold that produced ``mask``."""
    instance_scores: tuple[float, ...] = ()
    """Scores of the matched class's detections before thresholding (instance backends only)."""


class Segmenter(Protocol):
    """The contract of every backend."""

    name: str
    thresholds: "Thresholds"

    @classmethod
    def default_threshold(cls, weights=None) -> float:
        """The uncalibrated threshold of the backend with ``weights`` (categories without a calibrated one)."""
        ...

    def mask_at(self, confidence: np.ndarray, threshold: float) -> np.ndarray:
        """The (H, W) bool mask ``confidence`` gives at ``threshold`` (what calibration sweeps)."""
        ...

    def segment(
        self, rgb: np.ndarray, goal_text: str, category_ids: np.ndarray | None = None
    ) -> SegmentationResult:
        """``rgb`` (H, W, 3) uint8 and the goal text -> the goal mask at the image's resolution.

        ``category_ids`` (H, W) int32 are the renderer's per-pixel category ids; only ``gt`` needs them.
        """
        ...


@dataclass(frozen=True)
class Thresholds:
    """Per-category confidence thresholds of one segmenter (``default`` for uncalibrated names)."""

    default: float
    per_category: dict[str, float]

    def of(self, category: str | None) -> float:
        if category is None:
            return self.default
        return self.per_category.get(category, self.default)


def default_vocabulary() -> tuple[str, ...]:
    """Every category name of the platform vocabulary (seen and unseen)."""
    return tuple(c.name for c in vocabulary.VOCABULARY)


class VocabularyMatcher:
    """Maps a goal text to the nearest vocabulary entry by cosine similarity of text embeddings."""

    def __init__(self, names: tuple[str, ...], encoder=None) -> None:
        """``encoder`` is a text encoder (``ovnav.policy.text_encoder``); default: MiniLM, loaded on first need."""
        if not names:
            raise UserError("the segmenter vocabulary is empty; pass at least one category name")
        self.names = tuple(names)
        self._encoder = encoder
        self._name_vectors: np.ndarray | None = None  # (V, D), L2-normalised, encoded on first need
        self._cache: dict[str, str] = {}

    @property
    def encoder(self):
        if self._encoder is None:
            from ovnav.policy.text_encoder import build_text_encoder

            self._encoder = build_text_encoder("minilm")
        return self._encoder

    def nearest(self, goal_text: str) -> str:
        """The vocabulary name closest to ``goal_text`` (an exact name wins without encoding)."""
        text = vocabulary.normalise(goal_text)
        if text in self.names:
            return text
        if text not in self._cache:
            encoder = self.encoder
            if self._name_vectors is None:
                self._name_vectors = encoder.encode(list(self.names))
            vector = encoder.encode([text])[0]
            self._cache[text] = self.names[int(np.argmax(self._name_vectors @ vector))]
        return self._cache[text]


def check_rgb(rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"a segmenter takes an (H, W, 3) uint8 RGB image, got {rgb.dtype} {rgb.shape}")
    return rgb


def segmenter_dir(name: str) -> Path:
    """Where a segmenter's shipped files and calibration live: ``policies/segmenters/<name>/``."""
    return SEGMENTERS_DIR / name


def build_segmenter(
    name: str,
    vocabulary_names: tuple[str, ...] | None = None,
    thresholds_path: str | Path | None = None,
    weights: str | Path | None = None,
) -> Segmenter:
    """The backend called ``name`` (``gt``, ``yoloe`` or ``embedded``).

    ``vocabulary_names`` is the split's vocabulary (default: all 48 categories); ``thresholds_path``
    a calibration JSON (default: ``thresholds.json`` beside the weights when it exists, else
    uncalibrated); ``weights`` overrides the backend's weights file or folder.
    """
    if name not in SEGMENTERS:
        raise UserError(f"unknown segmenter {name!r}; choose one of: {', '.join(SEGMENTERS)}")
    module_name, class_name = SEGMENTERS[name].split(":")
    backend = getattr(importlib.import_module(module_name), class_name)
    from ovnav.perception.calibration import load_thresholds

    names = tuple(vocabulary.normalise(n) for n in vocabulary_names) if vocabulary_names else default_vocabulary()
    thresholds = load_thresholds(name, thresholds_path, default=backend.default_threshold(weights), weights=weights)
    return backend(vocabulary_names=names, thresholds=thresholds, weights=weights)
