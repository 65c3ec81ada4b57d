"""Predicted goal masks in the environment: the hook for evaluation and fine-tuning on predictions.

``PredictedMaskEnv`` wraps an ObjectNav env (Gymnasium API, observations as in ``ovnav.nav.env``):
every observation's ``goal_mask`` becomes the segmenter's prediction on ``rgb`` for ``goal_text``,
while the simulator's mask moves to ``info["gt_goal_mask"]``, so the reward's r_sem (computed by the
env from its own segmentation pass) and the policy's L_seg target stay ground truth. Optionally the
appendix H.1 lighting augmentation is applied to ``rgb`` first (the policy and the segmenter both see
the augmented image). With ``segmenter_image_size_px`` the segmenter sees the same view rendered
again at that size (the camera's own resolution, as on the robot, where the segmenter gets the full
camera frame and the policy a downscaled one) and its mask is resized to the policy's frame. Each
frame is scored with the H.2 metrics under ``info["category"]``::

    env = PredictedMaskEnv(ObjectNavEnv(config), build_segmenter("embedded"), lighting=LightingAugmentation(0))
    obs, info = env.reset(seed=0)          # obs["goal_mask"]: predicted; info["gt_goal_mask"]: GT
    ...
    env.seg_metrics.summary()               # {"fpr", "fnr", "mean_iou", "tp", ..., "per_category": {...}}

``wrap_env(env, name, ...)`` builds the segmenter by name first (for worker processes);
``add_segmenter_arguments(parser)`` + ``wrap_from_args(env, args)`` give a CLI the same options.
"""

from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np

from ovnav.errors import UserError
from ovnav.perception.augmentation import LightingAugmentation
from ovnav.perception.metrics import SegMetrics, frame_outcome


def predicted_observation(obs: dict, info: dict, segmenter, lighting: LightingAugmentation | None = None,
                          metrics: SegMetrics | None = None, segmenter_rgb: np.ndarray | None = None
                          ) -> tuple[dict, dict]:
    """Swap ``obs["goal_mask"]`` for the segmenter's prediction; the GT mask goes to ``info``.

    ``segmenter_rgb``: the (H', W', 3) uint8 image the segmenter sees instead of ``obs["rgb"]`` (the
    same view at another size; the lighting factors are the same on both); its mask is resized to
    (H, W), a pixel on when at least half of its area is. Returns new dicts: ``obs`` with ``rgb``
    (augmented when ``lighting``) and the predicted ``goal_mask`` (H, W) uint8; ``info`` with
    ``gt_goal_mask`` (H, W) uint8, ``seg_outcome`` (TP/FP/TN/FN), ``seg_iou`` (None for TN) and
    ``seg_category`` (the matched vocabulary entry).
    """
    obs, info = dict(obs), dict(info)
    gt_mask = np.asarray(obs["goal_mask"]).astype(np.uint8)
    seen = obs["rgb"] if segmenter_rgb is None else segmenter_rgb
    if lighting is not None:
        seen = lighting(seen)
        obs["rgb"] = seen if segmenter_rgb is None else lighting.again(obs["rgb"])
    result = segmenter.segment(seen, obs["goal_text"], obs.get("category_id"))
    obs["goal_mask"] = resize_mask(result.mask, gt_mask.shape)
    info["gt_goal_mask"] = gt_mask
    outcome, iou_value = frame_outcome(obs["goal_mask"], gt_mask)
    info["seg_outcome"], info["seg_iou"], info["seg_category"] = outcome, iou_value, result.category
    if metrics is not None:
        metrics.record(outcome, iou_value, str(info.get("category", result.category)))
    return obs, info


def resize_mask(mask: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """(H', W') bool mask -> (H, W) uint8 0/1; a pixel is on when at least half of its area is."""
    mask = np.asarray(mask).astype(np.uint8)
    if mask.shape == tuple(shape):
        return mask
    share = cv2.resize(mask.astype(np.float32), (shape[1], shape[0]), interpolation=cv2.INTER_AREA)
    return (share >= 0.5).astype(np.uint8)


class ViewAtSize:
    """The env's current camera view rendered again at ``(width, height)`` px (RGB only, same camera)."""

    def __init__(self, size_px: tuple[int, int]) -> None:
        self.size_px = tuple(size_px)
        self._world = None
        self._renderer = None

    def render(self, env: gym.Env) -> np.ndarray:
        """(height, width, 3) uint8 of the env's current view (``env.unwrapped.world`` after reset)."""
        from ovnav.sim.renderer import CameraRenderer

        world = env.unwrapped.world
        if world is not self._world:  # a new scene: a renderer for its model
            self.close()
            self._renderer = CameraRenderer(world.model, world.camera_name, *self.size_px, world.labels,
                                            depth=False, segmentation=False)
            self._world = world
        return self._renderer.render(world.data).rgb

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
        self._world = self._renderer = None


class PredictedMaskEnv(gym.Wrapper):
    """An env whose observed goal mask is a segmenter's prediction (GT kept in ``info``).

    ``segmenter_image_size_px``: (width, height) the segmenter's view is rendered at (default: the
    policy's frame itself); it must keep the frame's aspect ratio, so the field of view is the same.
    """

    def __init__(self, env: gym.Env, segmenter, lighting: LightingAugmentation | None = None,
                 segmenter_image_size_px: tuple[int, int] | None = None) -> None:
        super().__init__(env)
        self.segmenter = segmenter
        self.lighting = lighting
        self.seg_metrics = SegMetrics()
        self._view = None
        if segmenter_image_size_px is not None:
            height, width = env.observation_space["rgb"].shape[:2]
            seg_width, seg_height = segmenter_image_size_px
            if abs(seg_width / seg_height - width / height) > 0.01 * width / height:
                raise UserError(
                    f"--segmenter-image-size {seg_width}x{seg_height}: keep the policy frame's aspect "
                    f"{width}x{height} (e.g. {width * 4}x{height * 4}), or the segmenter sees another field of view")
            self._view = ViewAtSize((seg_width, seg_height))

    def _predicted(self, obs: dict, info: dict) -> tuple[dict, dict]:
        seen = None if self._view is None else self._view.render(self.env)
        return predicted_observation(obs, info, self.segmenter, self.lighting, self.seg_metrics, seen)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        return self._predicted(obs, info)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        obs, info = self._predicted(obs, info)
        return obs, reward, terminated, truncated, info

    def close(self):
        if self._view is not None:
            self._view.close()
        super().close()


def segmenter_predicts(segmenter: str | None) -> bool:
    """Whether goal masks from ``segmenter`` come from a perception model (``embedded``, ``yoloe``) rather than the
    simulator's segmentation (None or ``gt``) or nothing (``none``); a checkpoint then runs without its arrival STOP
    (``ovnav.policy.navigator.NavigationPolicy``)."""
    return segmenter not in (None, "gt", "none")


def wrap_env(env: gym.Env, segmenter: str | None, weights: str | Path | None = None,
             thresholds: str | Path | None = None, lighting_seed: int | None = None,
             segmenter_image_size_px: tuple[int, int] | None = None) -> gym.Env:
    """``env`` with predicted masks from the segmenter called ``segmenter`` (None or ``gt``: unchanged
    masks, only lighting when ``lighting_seed`` is given). ``thresholds``: a calibration JSON (default:
    the one beside the segmenter, if any). ``segmenter_image_size_px``: see ``PredictedMaskEnv``."""
    lighting = None if lighting_seed is None else LightingAugmentation(lighting_seed)
    if segmenter in (None, "gt"):
        return env if lighting is None else _LightingOnly(env, lighting)
    from ovnav.perception.segmenter import build_segmenter

    return PredictedMaskEnv(env, build_segmenter(segmenter, thresholds_path=thresholds, weights=weights), lighting,
                            None if segmenter_image_size_px is None else tuple(segmenter_image_size_px))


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
                        help="calibrated thresholds JSON (default: thresholds.json beside the segmenter's "
                             "weights, if any; 'none': uncalibrated)")
    parser.add_argument("--lighting-seed", type=int, default=None,
                        help="apply the appendix H.1 random lighting augmentation to rgb (seeded)")
    parser.add_argument("--segmenter-image-size", default=None, metavar="WxH",
                        help="the segmenter sees the view rendered at this size, e.g. 360x640 (the camera's own, "
                             "as on the robot); its mask is resized to the policy's frame (default: the frame)")


def wrap_from_args(env: gym.Env, args) -> gym.Env:
    """``wrap_env`` with the options of ``add_segmenter_arguments``."""
    from ovnav.sim.camera import parse_image_size

    return wrap_env(env, args.segmenter, args.segmenter_weights, args.segmenter_thresholds, args.lighting_seed,
                    parse_image_size(args.segmenter_image_size))
