"""The shipped embedded segmenter on fresh views of a scene it was not trained on.

It must beat the trivial baselines (an empty mask, the whole image) by a clear IoU margin on goals
that are in view, and stay mostly silent for goals that are not.
"""

import numpy as np
import pytest

from ovnav.paths import SCENES_DIR
from ovnav.perception.dataset import SceneViewRenderer
from ovnav.perception.metrics import SegMetrics, iou
from ovnav.perception.segmenter import build_segmenter
from ovnav.scenes import vocabulary
from ovnav.sim.camera import PROFILES

HELD_OUT_SCENE = "apartment_3"
"""A shipped apartment; the shipped weights were trained on generator seeds 1000+ (see the card)."""
MIN_GOAL_FRACTION = 0.01


@pytest.fixture(scope="module")
def views():
    rng = np.random.default_rng(11)
    goal_frames, empty_frames = [], []
    with SceneViewRenderer(SCENES_DIR / f"{HELD_OUT_SCENE}.xml", profiles=(PROFILES["ovon"],)) as renderer:
        for _ in range(40):
            if len(goal_frames) >= 6 and len(empty_frames) >= 6:
                break
            x, y = renderer.random_position(rng)
            rgb, ids = renderer.render_pose(x, y, rng.uniform(-np.pi, np.pi), PROFILES["ovon"])
            counts = np.bincount(ids.reshape(-1), minlength=len(vocabulary.VOCABULARY) + 1)[1:]
            big = np.flatnonzero(counts >= MIN_GOAL_FRACTION * ids.size) + 1
            if len(big) and len(goal_frames) < 6:
                goal_frames.append((rgb, ids, int(rng.choice(big))))
            absent = np.flatnonzero(counts == 0) + 1
            if len(empty_frames) < 6:
                empty_frames.append((rgb, ids, int(rng.choice(absent))))
    return goal_frames, empty_frames


@pytest.fixture(scope="module")
def segmenter():
    return build_segmenter("embedded")


def test_embedded_beats_trivial_baselines_on_a_held_out_scene(views, segmenter):
    goal_frames, _ = views
    assert len(goal_frames) >= 4
    ours, empty, whole = [], [], []
    for rgb, ids, goal in goal_frames:
        gt = ids == goal
        pred = segmenter.segment(rgb, vocabulary.by_id(goal).name).mask
        ours.append(iou(pred, gt))
        empty.append(iou(np.zeros_like(gt), gt))
        whole.append(iou(np.ones_like(gt), gt))
    baseline = max(np.mean(empty), np.mean(whole))
    print(f"held-out IoU: embedded {np.mean(ours):.3f}, empty {np.mean(empty):.3f}, whole image {np.mean(whole):.3f}")
    assert np.mean(ours) > baseline + 0.15, (np.mean(ours), np.mean(empty), np.mean(whole))


def test_goals_out_of_view_are_mostly_not_segmented(views, segmenter):
    _, empty_frames = views
    metrics = SegMetrics()
    for rgb, ids, goal in empty_frames:
        metrics.add(segmenter.segment(rgb, vocabulary.by_id(goal).name).mask, ids == goal)
    print(f"out-of-view goals: FPR {metrics.total.fpr:.3f} over {metrics.total.frames} frames")
    assert metrics.total.fpr < 0.5


def test_confidence_shapes_and_synonyms(views, segmenter):
    rgb, ids, goal = views[0][0]
    confidence = segmenter.confidence(rgb, ["sofa", "couch", "vase"])
    assert confidence.shape == (3, *rgb.shape[:2]) and confidence.dtype == np.float32
    assert 0.0 <= confidence.min() and confidence.max() <= 1.0
    result = segmenter.segment(rgb, "couch")
    assert result.category == "sofa" and result.mask.shape == rgb.shape[:2]


def test_calibration_at_the_navigation_image_size_records_it(tmp_path):
    import json

    from ovnav.cli import main

    out = tmp_path / "thresholds.json"
    status = main(["calibrate", "--segmenter", "embedded", "--scenes", "studio", "--frames-per-scene", "3",
                   "--image-size", "90x160", "--out", str(out), "--json"])
    saved = json.loads(out.read_text())
    assert status == 0
    assert saved["calibration"]["image_size_px"] == [90, 160]
    assert saved["calibration"]["frames"] >= 3  # an absent goal per view, a visible one when any


def test_calibration_on_several_episode_files_takes_n_from_each(tmp_path, capsys):
    import json

    from ovnav.cli import main
    from ovnav.nav.episodes import save
    from ovnav.nav.generate import GenerateConfig, generate

    files = []
    for seed, split in ((0, "train"), (1, "val_seen")):
        path = tmp_path / f"{split}.json.gz"
        save(path, generate(["studio"], GenerateConfig(split=split, n=3, seed=seed)), split)
        files.append(str(path))
    out = tmp_path / "thresholds.json"
    assert main(["calibrate", "--segmenter", "embedded", "--episodes", *files, "--n", "1", "2",
                 "--image-size", "90x160", "--out", str(out)]) == 0
    calibration = json.loads(out.read_text())["calibration"]
    assert calibration["episodes"] == files and calibration["split"] == ["train", "val_seen"]
    assert calibration["n"] == [1, 2] and calibration["frames"] >= 3 * 12  # 12 headings per episode
    capsys.readouterr()
    assert main(["calibrate", "--segmenter", "embedded", "--episodes", *files, "--n", "1", "2", "3",
                 "--out", str(tmp_path / "other.json")]) == 2
    assert "--n has 3 counts for 2 --episodes files" in capsys.readouterr().err
    assert not (tmp_path / "other.json").exists()
