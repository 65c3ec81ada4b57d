"""The predicted-mask env hook: the observed mask is the prediction, GT stays in info, metrics add up."""

import gymnasium as gym
import numpy as np

from ovnav.perception.augmentation import LightingAugmentation
from ovnav.perception.predicted_masks import PredictedMaskEnv, predicted_observation, wrap_env
from ovnav.perception.segmenter import SegmentationResult, Thresholds

H, W = 8, 10


class RedSegmenter:
    """Predicts the goal wherever the red channel is above 128 (a stand-in with the segmenter contract)."""

    name = "red"
    thresholds = Thresholds(0.5, {})

    def mask_at(self, confidence, threshold):
        return confidence >= threshold

    def segment(self, rgb, goal_text, category_ids=None):
        confidence = (rgb[..., 0] / 255.0).astype(np.float32)
        return SegmentationResult(self.mask_at(confidence, 0.5), confidence, goal_text, 0.5)


class ScriptedEnv(gym.Env):
    """Observations in the ObjectNav env's format: a red square that is the goal on even steps only."""

    observation_space = gym.spaces.Dict({})
    action_space = gym.spaces.Discrete(4)

    def __init__(self):
        self.t = 0

    def _obs(self):
        rgb = np.zeros((H, W, 3), np.uint8)
        rgb[2:5, 2:5, 0] = 255
        gt = np.zeros((H, W), np.uint8)
        if self.t % 2 == 0:
            gt[2:5, 2:5] = 1
        return {"rgb": rgb, "goal_mask": gt, "goal_embedding": np.zeros(4, np.float32), "prev_action": 0,
                "goal_text": "sofa"}

    def reset(self, *, seed=None, options=None):
        self.t = 0
        return self._obs(), {"category": "sofa"}

    def step(self, action):
        self.t += 1
        return self._obs(), 1.0, False, False, {"category": "sofa"}


def test_the_observed_mask_is_the_prediction_and_gt_moves_to_info():
    env = PredictedMaskEnv(ScriptedEnv(), RedSegmenter())
    obs, info = env.reset()
    assert obs["goal_mask"].dtype == np.uint8 and obs["goal_mask"][3, 3] == 1
    assert info["gt_goal_mask"][3, 3] == 1 and info["seg_outcome"] == "TP"
    obs, reward, terminated, truncated, info = env.step(1)
    assert reward == 1.0 and obs["goal_mask"].sum() == 9
    assert info["gt_goal_mask"].sum() == 0 and info["seg_outcome"] == "FP"
    env.step(1)
    counts = env.seg_metrics.per_category["sofa"]
    assert (counts.tp, counts.fp, counts.tn, counts.fn) == (2, 1, 0, 0)
    assert env.seg_metrics.summary()["fnr"] == 0.0


def test_lighting_changes_the_image_the_policy_and_segmenter_see():
    obs, info = ScriptedEnv().reset()
    lit, _ = predicted_observation(obs, info, RedSegmenter(), LightingAugmentation(seed=1))
    assert lit["rgb"].shape == obs["rgb"].shape and not np.array_equal(lit["rgb"], obs["rgb"])
    assert np.array_equal(obs["rgb"][2, 2], [255, 0, 0])  # the input observation is untouched


def test_wrap_env_without_a_predicting_segmenter_keeps_gt_masks():
    env = ScriptedEnv()
    assert wrap_env(env, None) is env
    lit = wrap_env(ScriptedEnv(), "gt", lighting_seed=0)
    obs, _ = lit.reset()
    assert obs["goal_mask"].sum() == 9 and "gt_goal_mask" not in _


def test_a_resized_mask_keeps_the_pixels_that_are_at_least_half_covered():
    from ovnav.perception.predicted_masks import resize_mask

    mask = np.zeros((4, 4), bool)
    mask[0, 0:2] = True  # top-left 2x2 cell: half covered -> on
    mask[2, 2] = True  # bottom-right cell: a quarter -> off
    mask[0:2, 3] = True  # top-right cell: half -> on
    assert resize_mask(mask, (2, 2)).tolist() == [[1, 1], [0, 0]]
    assert resize_mask(mask, (4, 4)).dtype == np.uint8


def test_a_segmenter_view_at_another_size_gets_the_same_lighting_and_its_mask_fits_the_frame():
    obs, info = ScriptedEnv().reset()
    big = np.repeat(np.repeat(obs["rgb"], 2, axis=0), 2, axis=1)  # the same view at twice the size
    plain, plain_info = predicted_observation(obs, info, RedSegmenter(), segmenter_rgb=big)
    assert plain["goal_mask"].shape == (H, W) and plain["goal_mask"].sum() == 9 and plain_info["seg_outcome"] == "TP"
    assert np.array_equal(plain["rgb"], obs["rgb"])  # the policy keeps its own frame
    lit, _ = predicted_observation(obs, info, RedSegmenter(), LightingAugmentation(seed=3), segmenter_rgb=big)
    assert np.array_equal(lit["rgb"], LightingAugmentation(seed=3)(obs["rgb"]))  # the first draw's factors
