"""The ground-truth segmenter (simulation only): the goal mask from the renderer's category ids."""

import numpy as np

from ovnav.errors import UserError
from ovnav.perception.segmenter import SegmentationResult, Thresholds, check_rgb
from ovnav.scenes import vocabulary


class GtSegmenter:
    """Exact goal masks from per-pixel category ids; the goal text resolves through the vocabulary."""

    name = "gt"
    DEFAULT_THRESHOLD = 0.5

    @classmethod
    def default_threshold(cls, weights=None) -> float:
        return cls.DEFAULT_THRESHOLD

    def __init__(self, vocabulary_names: tuple[str, ...], thresholds: Thresholds, weights=None) -> None:
        if weights is not None:
            raise UserError("the 'gt' segmenter has no weights; drop --segmenter-weights")
        self.vocabulary_names = vocabulary_names
        self.thresholds = thresholds

    def mask_at(self, confidence: np.ndarray, threshold: float) -> np.ndarray:
        return confidence >= threshold

    def segment(
        self, rgb: np.ndarray, goal_text: str, category_ids: np.ndarray | None = None
    ) -> SegmentationResult:
        """The pixels whose category is the one ``goal_text`` names (confidence 1 there, 0 elsewhere)."""
        rgb = check_rgb(rgb)
        if category_ids is None:
            raise UserError(
                "the 'gt' segmenter needs the renderer's category ids and works in simulation only; "
                "use --segmenter embedded or yoloe on the real robot"
            )
        if category_ids.shape != rgb.shape[:2]:
            raise ValueError(f"category ids {category_ids.shape} do not match the image {rgb.shape[:2]}")
        category = vocabulary.resolve(goal_text)
        if category is None:
            mask = np.zeros(rgb.shape[:2], bool)
        else:
            mask = category_ids == vocabulary.category_id(category)
        return SegmentationResult(
            mask=mask, confidence=mask.astype(np.float32), category=None if category is None else category.name,
            threshold=self.DEFAULT_THRESHOLD,
        )
