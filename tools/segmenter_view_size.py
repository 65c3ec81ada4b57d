"""Does the segmenter do better on the full camera frame than on the policy's frame? Same views, same GT.

    MUJOCO_GL=egl PYTHONPATH=platform python3 tools/segmenter_view_size.py \\
        --episodes scenes/episodes/val_seen.json.gz --n 20 --image-size 90x160

The views are those of ``platform calibrate --episodes`` (per episode: 12 headings at the start and
two goal viewpoints), rendered once at the camera profile's own size and once at ``--image-size``.
The segmenter (its calibrated thresholds; ``--segmenter-weights`` for other weights) runs on each;
the full-size mask is resized to ``--image-size`` (a pixel on when at least half of its area is),
and both are scored against the GT mask of the ``--image-size`` render with the appendix H.2 metrics.
"""

import argparse
import json

import numpy as np

from ovnav.nav import episodes as episode_io
from ovnav.perception.calibrate_cli import episode_views
from ovnav.perception.metrics import SegMetrics, frame_outcome
from ovnav.perception.predicted_masks import resize_mask
from ovnav.perception.segmenter import build_segmenter
from ovnav.scenes import vocabulary
from ovnav.sim.camera import parse_image_size, profile


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", required=True)
    parser.add_argument("--n", type=int, default=20, help="episodes to take views from (evenly spaced)")
    parser.add_argument("--image-size", default="90x160", metavar="WxH", help="the policy's frame")
    parser.add_argument("--camera", default="ovon")
    parser.add_argument("--segmenter", default="embedded")
    parser.add_argument("--segmenter-weights", default=None, help="other weights (their thresholds.json, if any)")
    args = parser.parse_args()

    segmenter = build_segmenter(args.segmenter, weights=args.segmenter_weights)
    episodes, _, _ = episode_io.load_with_info(args.episodes)
    full = profile(args.camera)
    small = full.with_resolution(*parse_image_size(args.image_size))
    scores = {f"{full.width_px}x{full.height_px}": SegMetrics(), f"{small.width_px}x{small.height_px}": SegMetrics()}
    on_full, on_small = scores.values()
    for (rgb_full, _, text), (rgb_small, ids_small, _) in zip(episode_views(episodes, full, args.n),
                                                               episode_views(episodes, small, args.n)):
        goal = vocabulary.resolve(text)
        gt = (ids_small == vocabulary.category_id(goal)).astype(np.uint8)
        for metrics, mask in ((on_full, resize_mask(segmenter.segment(rgb_full, text).mask, gt.shape)),
                              (on_small, segmenter.segment(rgb_small, text).mask)):
            metrics.record(*frame_outcome(mask, gt), text)
    keys = ("frames", "tp", "fp", "tn", "fn", "fpr", "fnr", "mean_iou")
    print(json.dumps({f"segmenter on {size}": {k: m.summary()[k] for k in keys} for size, m in scores.items()},
                     indent=2))


if __name__ == "__main__":
    main()
