"""Rendered segmentation views: shapes, seeded determinism, labels, and visible/absent goal sampling."""

import math

import numpy as np
import pytest

from ovnav.paths import SCENES_DIR
from ovnav.perception.dataset import SceneViewRenderer, camera_quat, sample_goals, visible_categories
from ovnav.scenes import vocabulary


@pytest.fixture()
def studio_views():
    with SceneViewRenderer(SCENES_DIR / "studio.xml") as views:
        yield views


def test_camera_quaternion_looks_along_the_heading():
    import mujoco

    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, camera_quat(math.pi / 2, 0.0))
    forward = -rotation.reshape(3, 3)[:, 2]
    up = rotation.reshape(3, 3)[:, 1]
    assert np.allclose(forward, [0, 1, 0], atol=1e-9) and np.allclose(up, [0, 0, 1], atol=1e-9)


def test_views_are_seeded_labelled_and_the_scene_is_restored(studio_views):
    base_rgba = studio_views.model.mat_rgba.copy()
    a = studio_views.render(np.random.default_rng(4), 6, 64)
    with SceneViewRenderer(SCENES_DIR / "studio.xml") as fresh:  # the same render history as studio_views
        b = fresh.render(np.random.default_rng(4), 6, 64)
    assert a.rgb.shape == (6, 64, 64, 3) and a.category_id.shape == (6, 64, 64)
    assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.category_id, b.category_id)
    assert np.array_equal(studio_views.model.mat_rgba, base_rgba)
    ids = np.unique(a.category_id)
    assert ids.max() <= len(vocabulary.VOCABULARY) and len(ids) > 1  # some labelled object is in view


def test_goals_are_visible_or_absent(studio_views):
    frames = studio_views.render(np.random.default_rng(1), 8, 64)
    rng = np.random.default_rng(0)
    visible_goals = sample_goals(frames, rng, p_visible=1.0)
    absent_goals = sample_goals(frames, rng, p_visible=0.0)
    for ids, seen, unseen in zip(frames.category_id, visible_goals, absent_goals):
        if len(visible_categories(ids)):
            assert seen in visible_categories(ids)
        assert not (ids == unseen).any()


def test_views_draw_their_render_size_from_the_given_long_sides():
    from ovnav.sim.camera import PROFILES

    ovon = PROFILES["ovon"]
    with SceneViewRenderer(SCENES_DIR / "studio.xml", profiles=(ovon,), view_long_sides_px=(160, 224)) as views:
        frames = views.render(np.random.default_rng(2), 8, 64)
        long_sides_px = {long_side for _, long_side in views._renderers}
    assert frames.rgb.shape == (8, 64, 64, 3)
    assert long_sides_px == {160, 224}  # 8 views used both: the policy's 90x160 frame and the 224 px render
    with pytest.raises(ValueError, match="long side must be >= 16 px"):
        SceneViewRenderer(SCENES_DIR / "studio.xml", view_long_sides_px=(8,))
