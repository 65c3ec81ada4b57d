"""The navigation loop's frame resizing: what the policy and the segmenter see from a camera of another size."""

import numpy as np

from ovnav.hal.loop import resize_frames


def test_frames_are_brought_to_the_policy_frame_size_without_mixing_depth_or_masks():
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.5, 4.0, (503, 283)).astype(np.float32)
    depth[:100] = np.nan  # no stereo match in the top rows
    mask = (rng.random((503, 283)) < 0.3).astype(np.uint8)
    obs = {"rgb": np.full((503, 283, 3), 200, np.uint8), "depth_m": depth, "goal_mask": mask, "odom.x_m": 1.5}
    out = resize_frames(obs, (90, 160))
    assert out["rgb"].shape == (160, 90, 3) and (out["rgb"] == 200).all()
    assert out["depth_m"].shape == (160, 90) and out["goal_mask"].shape == (160, 90)
    finite = out["depth_m"][np.isfinite(out["depth_m"])]
    assert np.isin(finite, depth).all() and np.isnan(out["depth_m"][:30]).all()  # nearest: no blended depths
    assert set(np.unique(out["goal_mask"])) <= {0, 1}
    assert out["odom.x_m"] == 1.5


def test_no_size_or_the_same_size_leaves_the_frames_alone():
    rgb = np.zeros((160, 90, 3), np.uint8)
    assert resize_frames({"rgb": rgb}, None)["rgb"] is rgb
    assert resize_frames({"rgb": rgb}, (90, 160))["rgb"] is rgb
