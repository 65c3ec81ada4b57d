"""YOLOE-v8-L-seg (ultralytics) as the goal segmenter: the paper's predicted-segmentation setup.

The model's classes are set once from the vocabulary with its own text prompts
(``set_classes(names, get_text_pe(names))``); each image runs at 224 px with confidence 0.01; the
goal text maps to the nearest vocabulary entry (MiniLM embedding) and the goal mask is the union of
that class's instance masks whose score reaches the class's calibrated threshold.

ultralytics is an optional extra (``pip install 'ovnav-platform[yoloe]'``) imported only here; the
weights are a local file (no download): ``--segmenter-weights PATH``, ``$OVNAV_YOLOE_WEIGHTS``, or
``policies/segmenters/yoloe/yoloe-v8l-seg.pt``.
"""

import os
from pathlib import Path

import cv2
import numpy as np

from ovnav.errors import UserError
from ovnav.perception.segmenter import SegmentationResult, Thresholds, VocabularyMatcher, check_rgb, segmenter_dir

WEIGHTS_FILE = "yoloe-v8l-seg.pt"
WEIGHTS_ENV = "OVNAV_YOLOE_WEIGHTS"
IMAGE_SIZE_PX = 224
RAW_CONFIDENCE = 0.01


def weights_path(weights: str | Path | None) -> Path:
    """The weights file to load: ``weights``, else ``$OVNAV_YOLOE_WEIGHTS``, else the shipped folder's file."""
    if weights is not None:
        return Path(weights)
    if os.environ.get(WEIGHTS_ENV):
        return Path(os.environ[WEIGHTS_ENV])
    return segmenter_dir("yoloe") / WEIGHTS_FILE


def load_model(path: Path):
    """The ultralytics YOLOE model at ``path``; UserErrors say how to get what is missing."""
    if not path.is_file():
        raise UserError(
            f"no YOLOE weights at {path}: copy {WEIGHTS_FILE} (ultralytics YOLOE-v8-L-seg, text/visual-prompt "
            f"model) there, or pass --segmenter-weights PATH or set {WEIGHTS_ENV}=PATH; nothing is downloaded"
        )
    try:
        from ultralytics import YOLOE
    except ImportError as err:
        raise UserError(
            "the 'yoloe' segmenter needs the optional ultralytics package: pip install 'ovnav-platform[yoloe]' "
            "(or use --segmenter embedded, which ships with the repository)"
        ) from err
    return YOLOE(str(path))


def _to_numpy(value) -> np.ndarray:
    """A torch tensor (any device) or array-like -> numpy."""
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    return np.asarray(value)


def class_confidence(result, class_index: int, shape_hw: tuple[int, int]) -> tuple[np.ndarray, tuple[float, ...]]:
    """Per-pixel confidence of one class from an ultralytics ``Results`` object.

    Returns ((H, W) float32: the best score among that class's instances covering each pixel, and
    the scores of those instances). Masks come at the image size (``retina_masks=True``); other sizes
    are resized.
    """
    height, width = shape_hw
    confidence = np.zeros((height, width), np.float32)
    if result.boxes is None or result.masks is None or len(result.boxes) == 0:
        return confidence, ()
    classes = _to_numpy(result.boxes.cls).astype(np.int64).reshape(-1)
    scores = _to_numpy(result.boxes.conf).astype(np.float32).reshape(-1)
    masks = _to_numpy(result.masks.data)  # (N, h, w) float 0/1
    chosen = np.flatnonzero(classes == class_index)
    for index in chosen:
        mask = masks[index]
        if mask.shape != (height, width):
            mask = cv2.resize(mask.astype(np.float32), (width, height), interpolation=cv2.INTER_LINEAR)
        confidence = np.where(mask > 0.5, np.maximum(confidence, scores[index]), confidence)
    return confidence, tuple(float(scores[i]) for i in chosen)


class YoloeSegmenter:
    """YOLOE with the vocabulary as its classes and per-category thresholds."""

    name = "yoloe"
    DEFAULT_THRESHOLD = 0.25
    """Uncalibrated threshold: ultralytics' default confidence."""

    @classmethod
    def default_threshold(cls, weights=None) -> float:
        return cls.DEFAULT_THRESHOLD

    def __init__(
        self, vocabulary_names: tuple[str, ...], thresholds: Thresholds, weights=None, model=None, encoder=None
    ) -> None:
        """``model`` is an already loaded YOLOE (else loaded from ``weights``); ``encoder`` the text encoder."""
        self.vocabulary_names = tuple(vocabulary_names)
        self.thresholds = thresholds
        self.model = model if model is not None else load_model(weights_path(weights))
        names = list(self.vocabulary_names)
        self.model.set_classes(names, self.model.get_text_pe(names))
        self.matcher = VocabularyMatcher(self.vocabulary_names, encoder)

    def mask_at(self, confidence: np.ndarray, threshold: float) -> np.ndarray:
        """The union of the instances whose score reaches ``threshold``."""
        return confidence >= threshold

    def segment(
        self, rgb: np.ndarray, goal_text: str, category_ids: np.ndarray | None = None
    ) -> SegmentationResult:
        rgb = check_rgb(rgb)
        category = self.matcher.nearest(goal_text)
        bgr = np.ascontiguousarray(rgb[..., ::-1])  # ultralytics reads numpy images as BGR
        result = self.model.predict(
            bgr, imgsz=IMAGE_SIZE_PX, conf=RAW_CONFIDENCE, retina_masks=True, verbose=False
        )[0]
        confidence, scores = class_confidence(result, self.vocabulary_names.index(category), rgb.shape[:2])
        threshold = self.thresholds.of(category)
        return SegmentationResult(
            mask=self.mask_at(confidence, threshold), confidence=confidence, category=category,
            threshold=threshold, instance_scores=scores,
        )
