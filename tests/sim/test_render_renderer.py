"""CameraRenderer against geometry known in closed form: a labelled box seen by a fixed camera."""

import math

import cv2
import mujoco
import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.scenes.labels import label_model
from ovnav.scenes.vocabulary import by_key, category_id
from ovnav.sim.renderer import CameraRenderer, category_pixel_counts, goal_mask, goal_mask_for_text

WIDTH_PX, HEIGHT_PX, FOVY_DEG = 160, 120, 60.0
WALL_X_M, WALL_HALF_THICKNESS_M = 4.0, 0.05
CHAIR_CENTRE_M, CHAIR_HALF_M = np.array([2.0, 0.4, 1.1]), np.array([0.2, 0.25, 0.3])
HIDDEN_GEOMS = 300
"""Spheres behind the wall, declared first; labelled as boxes, they push the instance ids past 255."""


def _scene_xml(label_hidden: bool) -> str:
    spheres = []
    for i in range(HIDDEN_GEOMS):
        name = f'name="obj:box:{i}" ' if label_hidden else ""
        spheres.append(f'<geom {name}type="sphere" size=".02" pos="{WALL_X_M + 1} {0.01 * i} 1"/>')
    return SCENE_XML.replace("<!--hidden-->", "".join(spheres))


SCENE_XML = f"""
<mujoco>
  <visual><quality shadowsize="2048" offsamples="4"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" castshadow="true"/>
    <!--hidden-->
    <geom name="floor" type="plane" size="10 10 .1" rgba=".5 .5 .5 1"/>
    <geom name="wall" type="box" pos="{WALL_X_M} 0 3" size="{WALL_HALF_THICKNESS_M} 5 3" rgba=".9 .9 .8 1"/>
    <body name="obj:chair:0" pos="{' '.join(map(str, CHAIR_CENTRE_M))}">
      <geom type="box" size="{' '.join(map(str, CHAIR_HALF_M))}" rgba=".8 .2 .2 1"/>
    </body>
    <geom name="obj:sofa:by_wall" type="box" pos="3 -0.9 0.5" size=".3 .4 .3" rgba=".2 .2 .8 1"/>
    <body name="robot_base" pos="0.8 0 0.85">
      <geom type="sphere" size=".08" rgba=".1 .1 .1 1"/>
    </body>
    <camera name="eye" pos="0 0 1" xyaxes="0 -1 0 0 0 1" fovy="{FOVY_DEG}"/>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module", params=[False, True], ids=["ids_in_red_byte", "wide_ids"])
def scene(request):
    model = mujoco.MjModel.from_xml_string(_scene_xml(label_hidden=request.param))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, label_model(model, "test scene")


@pytest.fixture(scope="module")
def frame(scene):
    model, data, labels = scene
    with CameraRenderer(model, "eye", WIDTH_PX, HEIGHT_PX, labels) as renderer:
        return renderer.render(data)


def _project_px(points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Continuous image coordinates (u right, v down; pixel i spans [i, i+1)) of (N, 3) world points.

    The pinhole camera 'eye' sits at (0, 0, 1) looking along +x; image right is world -y, up is +z.
    """
    focal_px = HEIGHT_PX / 2 / math.tan(math.radians(FOVY_DEG) / 2)
    forward, right, up = points_m[:, 0], -points_m[:, 1], points_m[:, 2] - 1.0
    return WIDTH_PX / 2 + focal_px * right / forward, HEIGHT_PX / 2 - focal_px * up / forward


def _projected_box_mask(centre_m: np.ndarray, half_m: np.ndarray) -> np.ndarray:
    """(H, W) bool: the convex hull of the projected box corners, filled at pixel centres."""
    corners = centre_m + half_m * np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    u_px, v_px = _project_px(corners)
    hull = cv2.convexHull(np.stack([u_px - 0.5, v_px - 0.5], 1).astype(np.float32))  # cv2: integer = pixel centre
    mask = np.zeros((HEIGHT_PX, WIDTH_PX), np.uint8)
    cv2.fillConvexPoly(mask, np.round(hull * 256).astype(np.int32), 1, lineType=cv2.LINE_8, shift=8)
    return mask.astype(bool)


def test_frame_shapes_and_types(frame):
    assert frame.rgb.shape == (HEIGHT_PX, WIDTH_PX, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth_m.shape == (HEIGHT_PX, WIDTH_PX) and frame.depth_m.dtype == np.float32
    assert frame.instance_id.dtype == np.int32 and frame.category_id.dtype == np.int32


def test_category_mask_matches_projection(scene, frame):
    expected = _projected_box_mask(CHAIR_CENTRE_M, CHAIR_HALF_M)
    rendered = goal_mask(frame, by_key("chair"))
    iou = (expected & rendered).sum() / (expected | rendered).sum()
    assert expected.sum() > 500
    assert iou > 0.9, f"IoU {iou:.3f}"
    chair = scene[2].of_category(by_key("chair"))[0]
    assert set(np.unique(frame.instance_id[rendered])) == {chair.instance_id}


def test_depth_is_metric_distance_along_the_axis(frame):
    wall_m = WALL_X_M - WALL_HALF_THICKNESS_M
    top_rows = frame.depth_m[:5]  # above every object: the wall
    np.testing.assert_allclose(top_rows, wall_m, atol=2e-3)
    front_centre_m = CHAIR_CENTRE_M - [CHAIR_HALF_M[0], 0, 0]
    u_px, v_px = _project_px(front_centre_m[None])
    row, col = int(v_px[0]), int(u_px[0])
    np.testing.assert_allclose(frame.depth_m[row - 2 : row + 3, col - 2 : col + 3], front_centre_m[0], atol=2e-3)


def test_unlabelled_and_robot_pixels_are_zero(frame):
    labelled = frame.category_id > 0
    assert not labelled[:5].any(), "wall pixels must be background"
    assert not labelled[-5:].any(), "floor pixels must be background"
    centre = (HEIGHT_PX // 2 + 20, WIDTH_PX // 2)  # where the unlabelled 'robot_base' sphere projects
    assert frame.depth_m[centre] < 1.0
    assert frame.category_id[centre] == 0 and frame.instance_id[centre] == 0
    # Only the chair and the sofa are in view: the labelled boxes behind the wall stay hidden.
    assert set(np.unique(frame.category_id)) == {0, category_id(by_key("chair")), category_id(by_key("sofa"))}


def test_goal_mask_for_text_with_synonym(frame):
    couch = goal_mask_for_text(frame, "Couch")
    np.testing.assert_array_equal(couch, goal_mask(frame, by_key("sofa")))
    assert couch.sum() > 100 and not (couch & goal_mask(frame, by_key("chair"))).any()
    assert category_pixel_counts(frame)[category_id(by_key("sofa"))] == couch.sum()
    with pytest.raises(UserError, match="scenes list --categories"):
        goal_mask_for_text(frame, "spaceship")


def test_rgb_only_and_quality_settings_restored(scene, frame):
    model, data, labels = scene
    with CameraRenderer(model, "eye", WIDTH_PX, HEIGHT_PX, labels, depth=False, segmentation=False) as renderer:
        rgb_only = renderer.render(data)
    assert rgb_only.depth_m is None and rgb_only.category_id is None
    np.testing.assert_array_equal(rgb_only.rgb, frame.rgb)
    assert (model.vis.quality.shadowsize, model.vis.quality.offsamples) == (2048, 4)
    chair_rgb = frame.rgb[goal_mask(frame, by_key("chair"))].mean(0)
    assert chair_rgb[0] > 2 * chair_rgb[2], "the chair is red"


def test_shadows_and_multisampling_change_rgb_but_not_ids_or_depth(scene, frame):
    model, data, labels = scene
    with CameraRenderer(model, "eye", WIDTH_PX, HEIGHT_PX, labels, shadows=True, multisample=True) as renderer:
        fancy = renderer.render(data)
    assert np.abs(fancy.rgb.astype(int) - frame.rgb).max() > 10, "the shadow of the chair darkens the floor"
    np.testing.assert_array_equal(fancy.instance_id, frame.instance_id)
    np.testing.assert_array_equal(fancy.depth_m, frame.depth_m)


def test_larger_than_default_framebuffer_and_closing(scene):
    model, data, labels = scene
    renderer = CameraRenderer(model, "eye", 700, 500, labels, segmentation=False)
    assert renderer.render(data).depth_m.shape == (500, 700)
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (640, 480)
    renderer.close()
    renderer.close()
    with pytest.raises(RuntimeError, match="after close"):
        renderer.render(data)


def test_unknown_camera_lists_cameras(scene):
    model, _, labels = scene
    with pytest.raises(UserError, match="'eye'"):
        CameraRenderer(model, "nose", 32, 32, labels)
