"""Calibrate a segmenter's per-category confidence thresholds on a calibration split.

    platform calibrate --segmenter embedded --episodes scenes/episodes/train.json.gz --n 60
    platform calibrate --segmenter embedded --episodes scenes/episodes/train.json.gz \
        scenes/episodes/dev_unseen.json.gz --n 30 40
    platform calibrate --segmenter yoloe --scenes apartment_0 apartment_1 --frames-per-scene 120

Frames are rendered at the camera profile's full resolution (as the env gives them), or at
``--image-size`` (calibrate at the size the policy is evaluated at: ``90x160``). They come
from episode files (per episode: the start pose turned through 12 headings of 30 deg, plus up to
two goal viewpoints facing the nearest goal instance; the goal is the episode's text) or, with
``--scenes``, from random navigable views of scenes, each scored for one visible goal (when any) and
one absent goal. Use a split you will not evaluate on (``train``, or other scenes): the file
records what it was calibrated on. Per category the threshold on the grid 0.01, 0.05, 0.1 ...
0.5 with the best frame accuracy (TP + TN) / frames of the appendix H.2 outcomes is kept (ties: the
value nearest the segmenter's default; categories with fewer than ``--min-frames`` frames keep the
default). Writes ``thresholds.json`` beside the segmenter's weights (the shipped ones, or
``--segmenter-weights``; ``--out`` elsewhere), where ``build_segmenter`` finds it for those weights,
and prints the before / after H.2 metrics.
"""

import argparse
import itertools
import math
from pathlib import Path

import numpy as np

from ovnav.console import emit
from ovnav.errors import UserError
from ovnav.perception.calibration import (
    CRITERION, THRESHOLD_GRID, CalibrationFrame, calibrate, default_thresholds_path, report, save_thresholds,
)
from ovnav.perception.segmenter import SEGMENTERS, Thresholds, build_segmenter

HEADINGS = 12
VIEWPOINTS_PER_EPISODE = 2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--segmenter", required=True, choices=sorted(SEGMENTERS), help="which segmenter")
    parser.add_argument("--segmenter-weights", type=Path, default=None, help="the segmenter's weights file or folder")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--episodes", type=Path, nargs="+",
                        help="calibration episode files (not the evaluation split); several cover more "
                             "categories, e.g. a train split for the seen ones and a dev split for the unseen")
    source.add_argument("--scenes", nargs="+", help="calibrate on random views of these scenes instead")
    parser.add_argument("--n", type=int, nargs="+", default=[60],
                        help="episodes to use from each --episodes file (evenly spaced): one count for all, "
                             "or one per file")
    parser.add_argument("--frames-per-scene", type=int, default=120, help="views per scene with --scenes")
    parser.add_argument("--camera", default="ovon", help="camera profile of the rendered views")
    parser.add_argument("--image-size", default=None, metavar="WxH",
                        help="render the views at this size (as 'platform eval --image-size' does; "
                             "default: the camera profile's own resolution)")
    parser.add_argument("--lighting-seed", type=int, default=None,
                        help="apply the H.1 lighting augmentation to the views (seeded)")
    parser.add_argument("--min-frames", type=int, default=5, help="fewer frames than this keep the default")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None,
                        help="thresholds JSON (default: beside the segmenter's weights)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def episode_views(episodes, camera, n: int):
    """(rgb, category_ids, goal_text) of each episode's start headings and goal viewpoints."""
    from ovnav.perception.dataset import SceneViewRenderer
    from ovnav.scenes.library import resolve_scene

    by_scene: dict[str, list] = {}
    for episode in episodes[:: max(1, len(episodes) // n)][:n]:  # spread over the file's scenes and goals
        by_scene.setdefault(episode.scene, []).append(episode)
    for scene, group in by_scene.items():
        with SceneViewRenderer(resolve_scene(scene), profiles=(camera,), long_side_px=None) as views:
            for episode in group:
                x, y = episode.start_xy_m
                for k in range(HEADINGS):
                    yaw = episode.start_yaw_rad + 2 * math.pi * k / HEADINGS
                    yield (*views.render_pose(x, y, yaw, camera), episode.goal_text)
                targets = _instance_centres(views, episode.goal_instances)
                viewpoints = episode.goal_set.all_viewpoints_xy_m()
                for vx, vy in viewpoints[:: max(1, len(viewpoints) // VIEWPOINTS_PER_EPISODE)][:VIEWPOINTS_PER_EPISODE]:
                    if len(targets) == 0:
                        break
                    tx, ty = targets[np.argmin(np.hypot(targets[:, 0] - vx, targets[:, 1] - vy))]
                    yield (*views.render_pose(vx, vy, math.atan2(ty - vy, tx - vx), camera), episode.goal_text)


def _instance_centres(views, instance_names) -> np.ndarray:
    """(N, 2) world x, y of the named instances' geoms (mean of their centres)."""
    import mujoco

    mujoco.mj_kinematics(views.model, views.data)
    names = set(instance_names)
    centres = [np.mean([views.data.geom_xpos[g][:2] for g in instance.geom_ids], axis=0)
               for instance in views.labels.instances if instance.name in names]
    return np.array(centres).reshape(-1, 2)


def _scene_views(scenes: list[str], camera, frames_per_scene: int, seed: int):
    """Per random view: one visible goal (when any) and one goal absent from the view."""
    from ovnav.perception.dataset import SceneViewRenderer, visible_categories
    from ovnav.scenes import vocabulary
    from ovnav.scenes.library import resolve_scene

    rng = np.random.default_rng(seed)
    every_id = np.arange(1, len(vocabulary.VOCABULARY) + 1)
    for scene in scenes:
        with SceneViewRenderer(resolve_scene(scene), profiles=(camera,), long_side_px=None) as views:
            for _ in range(frames_per_scene):
                x, y = views.random_position(rng)
                rgb, ids = views.render_pose(x, y, rng.uniform(-math.pi, math.pi), camera)
                visible = visible_categories(ids)
                if len(visible):
                    yield rgb, ids, vocabulary.by_id(int(rng.choice(visible))).name
                absent = np.setdiff1d(every_id, np.unique(ids))
                yield rgb, ids, vocabulary.by_id(int(rng.choice(absent))).name


def collect_frames(segmenter, views, lighting=None) -> list[CalibrationFrame]:
    """Run ``segmenter`` on every (rgb, category ids, goal text) view; GT = the goal category's pixels."""
    from ovnav.scenes import vocabulary

    frames = []
    for rgb, ids, goal_text in views:
        if lighting is not None:
            rgb = lighting(rgb)
        result = segmenter.segment(rgb, goal_text, ids)
        goal = vocabulary.resolve(goal_text)
        gt = ids == vocabulary.category_id(goal) if goal is not None else np.zeros(ids.shape, bool)
        frames.append(CalibrationFrame(result.category or goal_text, result.confidence, gt))
    return frames


def _text(result: dict, path: Path) -> str:
    b, a = result["before"], result["after"]
    lines = [f"{'':<8} {'frames':>6} {'FPR':>6} {'FNR':>6} {'mIoU':>6}"]
    for name, row in (("before", b), ("after", a)):
        lines.append(f"{name:<8} {row['frames']:>6} {row['fpr']:>6.3f} {row['fnr']:>6.3f} {row['mean_iou']:>6.3f}")
    lines.append("")
    lines.append(f"{'category':<18} {'n':>4} {'thr':>5} {'FPR b/a':>12} {'FNR b/a':>12}")
    for name, row in result["per_category"].items():
        rb, ra = row["before"], row["after"]
        lines.append(f"{name:<18} {rb['frames']:>4} {row['threshold']:>5.2f} {rb['fpr']:>5.2f}/{ra['fpr']:<5.2f}"
                     f"  {rb['fnr']:>5.2f}/{ra['fnr']:<5.2f}")
    lines.append(f"\nthresholds written to {path}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from ovnav.perception.augmentation import LightingAugmentation
    from ovnav.sim.camera import parse_image_size, profile

    camera = profile(args.camera)
    image_size_px = parse_image_size(args.image_size)
    if image_size_px is not None:
        camera = camera.with_resolution(*image_size_px)
    segmenter = build_segmenter(args.segmenter, weights=args.segmenter_weights)
    default = type(segmenter).default_threshold(args.segmenter_weights)
    segmenter.thresholds = Thresholds(default, {})  # score every frame uncalibrated
    lighting = None if args.lighting_seed is None else LightingAugmentation(args.lighting_seed)
    if args.episodes is not None:
        from ovnav.nav import episodes as episode_io

        counts = args.n * len(args.episodes) if len(args.n) == 1 else args.n
        if len(counts) != len(args.episodes):
            raise UserError(f"--n has {len(args.n)} counts for {len(args.episodes)} --episodes files; "
                            "give one count for all, or one per file")
        loaded = [(path, *episode_io.load_with_info(path)[:2]) for path in args.episodes]
        for path, episodes, _ in loaded:
            if not episodes:
                raise UserError(f"{path}: no episodes to calibrate on")
        views = itertools.chain.from_iterable(episode_views(episodes, camera, n)
                                              for (_, episodes, _), n in zip(loaded, counts))
        source = {"episodes": [str(path) for path, _, _ in loaded], "split": [split for _, _, split in loaded],
                  "n": [min(n, len(episodes)) for (_, episodes, _), n in zip(loaded, counts)]}
    else:
        views = _scene_views(args.scenes, camera, args.frames_per_scene, args.seed)
        source = {"scenes": list(args.scenes), "frames_per_scene": args.frames_per_scene, "seed": args.seed}
    frames = collect_frames(segmenter, views, lighting)
    thresholds = calibrate(frames, default, THRESHOLD_GRID, segmenter.mask_at, args.min_frames)
    result = report(frames, thresholds, default, segmenter.mask_at)
    out = args.out or default_thresholds_path(args.segmenter, args.segmenter_weights)
    calibration = {**source, "camera": args.camera, "image_size_px": [camera.width_px, camera.height_px],
                   "lighting_seed": args.lighting_seed, "frames": len(frames),
                   "before": result["before"], "after": result["after"]}
    save_thresholds(out, args.segmenter, default, thresholds, calibration)
    emit({"thresholds": thresholds, "criterion": CRITERION, "out": out, **result}, args.json, _text(result, out))
    return 0
