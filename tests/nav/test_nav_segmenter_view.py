"""The segmenter's own view in a real env: the same camera rendered at a larger size, as on the robot."""

import cv2
import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.nav.env import EnvConfig, ObjectNavEnv
from ovnav.perception.predicted_masks import PredictedMaskEnv
from ovnav.perception.segmenter import SegmentationResult, Thresholds
from ovnav.sim.actions import Action


class RecordingSegmenter:
    """Keeps the images it is given; predicts the bright pixels (the segmenter contract)."""

    name = "recording"
    thresholds = Thresholds(0.5, {})

    def __init__(self):
        self.images = []

    def mask_at(self, confidence, threshold):
        return confidence >= threshold

    def segment(self, rgb, goal_text, category_ids=None):
        self.images.append(rgb)
        confidence = (rgb.mean(axis=-1) / 255.0).astype(np.float32)
        return SegmentationResult(self.mask_at(confidence, 0.5), confidence, goal_text, 0.5)


def _mean_abs_diff(big: np.ndarray, small: np.ndarray) -> float:
    shrunk = cv2.resize(big, (small.shape[1], small.shape[0]), interpolation=cv2.INTER_AREA)
    return float(np.abs(shrunk.astype(np.int16) - small.astype(np.int16)).mean())


def test_the_segmenter_sees_the_current_view_at_four_times_the_frame(two_rooms_episodes, embeddings):
    path, _ = two_rooms_episodes
    segmenter = RecordingSegmenter()
    env = PredictedMaskEnv(ObjectNavEnv(EnvConfig(episodes=str(path), image_size_px=(90, 160)),
                                        goal_embeddings=embeddings), segmenter, segmenter_image_size_px=(360, 640))
    try:
        first, _ = env.reset(seed=0)
        turned, *_ = env.step(int(Action.TURN_LEFT))
    finally:
        env.close()
    assert [image.shape for image in segmenter.images] == [(640, 360, 3), (640, 360, 3)]
    assert first["goal_mask"].shape == (160, 90) and first["rgb"].shape == (160, 90, 3)
    same_view = _mean_abs_diff(segmenter.images[1], turned["rgb"])
    other_view = _mean_abs_diff(segmenter.images[0], turned["rgb"])
    assert same_view < 6.0 < other_view  # it follows the robot: the view after the turn, not before


def test_a_segmenter_view_with_another_aspect_is_refused(two_rooms_episodes, embeddings):
    path, _ = two_rooms_episodes
    env = ObjectNavEnv(EnvConfig(episodes=str(path), image_size_px=(90, 160)), goal_embeddings=embeddings)
    try:
        with pytest.raises(UserError, match="keep the policy frame's aspect 90x160"):
            PredictedMaskEnv(env, RecordingSegmenter(), segmenter_image_size_px=(640, 360))
    finally:
        env.close()
