"""The per-step reward of OVSegDT (method.md "Reward").

    r = slack + collision * [collided] + success * [success] + r_sem
    r_sem = 0.5 * (clip(d*_{t-1} - d*_t, -1, 1) + clip(s*_t - s*_{t-1}, -1, 1))

``d*`` is the running minimum geodesic distance (metres) to the nearest goal viewpoint, ``s*`` the
running maximum goal-mask pixel count divided by 1000, counted at the benchmark's 360 x 640
(= 640 x 360) pixels. A mask of another resolution is rescaled to that pixel total
(``count * 230400 / (H * W)``), so the area term means the same fraction of the image at any
resolution. Both running extrema only improve, so r_sem never punishes and only rewards progress.
"""

import math
from dataclasses import dataclass

REFERENCE_PIXELS = 640 * 360


@dataclass(frozen=True)
class RewardConfig:
    slack: float = -0.001
    collision: float = -0.003
    success: float = 5.0
    semantic_weight: float = 0.5
    """Factor of the summed clipped progress terms; 0 switches r_sem off (the paper's ablation)."""
    semantic_clip: float = 1.0
    area_pixels_per_unit: float = 1000.0
    reference_pixels: int = REFERENCE_PIXELS


@dataclass(frozen=True)
class RewardTerms:
    slack: float
    collision: float
    success: float
    semantic_distance: float
    """0.5 * clip(d*_{t-1} - d*_t) (already weighted)."""
    semantic_area: float
    """0.5 * clip(s*_t - s*_{t-1}) (already weighted)."""

    @property
    def total(self) -> float:
        return self.slack + self.collision + self.success + self.semantic_distance + self.semantic_area


def mask_area_units(mask_pixels: int, height_px: int, width_px: int, config: RewardConfig = RewardConfig()) -> float:
    """The goal-mask area as the reward counts it: pixels rescaled to 640 x 360, divided by 1000."""
    scale = config.reference_pixels / float(height_px * width_px)
    return mask_pixels * scale / config.area_pixels_per_unit


def _clip(value: float, bound: float) -> float:
    return max(-bound, min(bound, value))


class RewardTracker:
    """Keeps ``d*`` and ``s*`` across one episode and turns each step's outcome into ``RewardTerms``."""

    def __init__(self, config: RewardConfig = RewardConfig()):
        self.config = config
        self.best_distance_m = math.inf
        self.best_area = 0.0

    def reset(self, distance_m: float, area_units: float) -> None:
        """Start an episode at the initial distance and mask area (``mask_area_units``)."""
        self.best_distance_m = float(distance_m)
        self.best_area = float(area_units)

    def step(self, distance_m: float, area_units: float, collided: bool, success: bool) -> RewardTerms:
        """The reward of a step that ended at ``distance_m`` with mask area ``area_units``."""
        c = self.config
        new_distance = min(self.best_distance_m, float(distance_m))
        new_area = max(self.best_area, float(area_units))
        distance_gain = self.best_distance_m - new_distance if math.isfinite(self.best_distance_m) else 0.0
        area_gain = new_area - self.best_area
        self.best_distance_m, self.best_area = new_distance, new_area
        return RewardTerms(
            slack=c.slack,
            collision=c.collision if collided else 0.0,
            success=c.success if success else 0.0,
            semantic_distance=c.semantic_weight * _clip(distance_gain, c.semantic_clip),
            semantic_area=c.semantic_weight * _clip(area_gain, c.semantic_clip),
        )
