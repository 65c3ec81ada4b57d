"""Predicted goal masks in the environment: the hook for evaluation and fine-tuning on predictions.

``PredictedMaskEnv`` wraps an ObjectNav env (Gymnasium API, observations as in ``ovnav.nav.env``):
every observation's ``goal_mask`` becomes the segmenter's prediction on ``rgb`` for ``goal_text``,
while the simulator's mask moves to ``info["gt_goal_mask"]``, so the reward's r_sem (computed by the
env from its own segmentation pass) and the policy's L_seg target stay ground truth. Optionally the
appendix H.1 lighting augmentation is applied to ``rgb`` first (the policy and the segmenter both see
the augmented image). Each frame is scored with the H.2 metrics under ``info["category"]``::

    env = PredictedMaskEnv(ObjectNavEnv(config), build_segmenter("embedded"), lighting=LightingAugmentation(0))
    obs, info = env.reset(seed=0)          # obs["goal_mask"]: predicted; info["gt_goal_mask"]: GT
    ...
    env.seg_metrics.summary()               # {"fpr", "fnr", "mean_iou", "tp", ..., "per_category": {...}}

``wrap_env(env, name, ...)`` builds the segmenter by name first (for worker processes);
``add_segmenter_arguments(parser)`` + ``wrap_from_args(env, args)`` give a CLI the same options.
"""

from pathlib import Path

import gymnasium as gym
import numpy as np

from ovnav.perception.augmentation import LightingAugmentation
from ovnav.perception.metrics import SegMetrics, frame_outcome


def predicted_observation(obs: dict, info: dict, segmenter, lighting: LightingAugmentation | None = None,
                          metrics: SegMetrics | None = None) -> tuple[dict, dict]:
    """Swap ``obs["goal_mask"]`` for the segmenter's prediction; the GT mask goes to ``info``.

    Returns new dicts: ``obs`` with ``rgb`` (augmented when ``lighting``) and the predicted
    ``goal_mask`` (H, W) uint8; ``info`` with ``gt_goal_mask`` (H, W) uint8, ``seg_outcome``
    (TP/FP/TN/FN), ``seg_iou`` (None for TN) and ``seg_category`` (the matched vocabulary entry).
    """
    obs, info = dict(obs), dict(info)
    gt_mask = np.asarray(obs["goal_mask"]).astype(np.uint8)
    if lighting is not None:
        obs["rgb"] = lighting(obs["rgb"])
    result = segmenter.segment(obs["rgb"], obs["goal_text"], obs.get("category_id"))
    obs["goal_mask"] = result.mask.astype(np.uint8)
    info["gt_goal_mask"] = gt_mask
    outcome, iou_value = frame_outcome(result.mask, gt_mask)
    info["seg_outcome"], info["seg_iou"], info["seg_category"] = outcome, iou_value, result.category
    if metrics is not None:
        metrics.record(outcome, iou_value, str(info.get("category", result.category)))
    return obs, info


class PredictedMaskEnv(gym.Wrapper):
    """An env whose observed goal mask is a segmenter's prediction (GT kept in ``info``)."""

    def __init__(self, env: gym.Env, segmenter, lighting: LightingAugmentation | None = None) -> None:
        super().__init__(env)
        self.segmenter = segmenter
        self.lighting = lighting
        self.seg_metrics = SegMetrics()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        return predicted_observation(obs, info, self.segmenter, self.lighting, self.seg_metrics)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        obs, info = predicted_observation(obs, info, self.segmenter, self.lighting, self.seg_metrics)
        return obs, reward, terminated, truncated, info


def wrap_env(env: gym.Env, segmenter: str | None, weights: str | Path | None = None,
             thresholds: str | Path | None = None, lighting_seed: int | None = None) -> gym.Env:
    """``env`` with predicted masks from the segmenter called ``segmenter`` (None or ``gt``: unchanged
    masks, only lighting when ``lighting_seed`` is given). ``thresholds``: a calibration JSON (default:
    the one beside the segmenter, if any)."""
    lighting = None if lighting_seed is None else LightingAugmentation(lighting_seed)
    if segmenter in (None, "gt"):
        return env if lighting is None else _LightingOnly(env, lighting)
    from ovnav.perception.segmenter import build_segmenter

    return PredictedMaskEnv(env, build_segmenter(segmenter, thresholds_path=thresholds, weights=weights), lighting)


class _LightingOnly(gym.ObservationWrapper):
    """Only the lighting augmentation of ``rgb`` (GT masks stay)."""

    def __init__(self, env: gym.Env, lighting: LightingAugmentation) -> None:
        super().__init__(env)
        self.lighting = lighting

    def observation(self, observation: dict) -> dict:
        return {**observation, "rgb": self.lighting(observation["rgb"])}


def add_segmenter_arguments(parser) -> None:
    """The predicted-mask options shared by ``platform eval`` and ``platform train``."""
    parser.add_argument("--segmenter", default=None,
                        help="goal masks from this segmenter (embedded, yoloe) instead of the simulator's")
    parser.add_argument("--segmenter-weights", type=Path, default=None, help="the segmenter's weights file or folder")
    parser.add_argument("--segmenter-thresholds", type=Path, default=None,
                        help="calibrated thresholds JSON (default: thresholds.json beside the segmenter, if any; "
                             "'none': uncalibrated)")
    parser.add_argument("--lighting-seed", type=int, default=None,
                        help="apply the appendix H.1 random lighting augmentation to rgb (seeded)")


def wrap_from_args(env: gym.Env, args) -> gym.Env:
    """``wrap_env`` with the options of ``add_segmenter_arguments``."""
    return wrap_env(env, args.segmenter, args.segmenter_weights, args.segmenter_thresholds, args.lighting_seed)
