"""'platform render' end to end in a subprocess: the files it writes and how it refuses bad input."""

import json
import os
import subprocess
import sys

import cv2
import mujoco
import numpy as np

from ovnav.scenes.library import resolve_scene
from ovnav.scenes.occupancy import occupancy_grid
from ovnav.scenes.vocabulary import by_id

WIDTH_PX, HEIGHT_PX = 72, 96


def _platform(*args: str, **env: str) -> subprocess.CompletedProcess:
    environment = {**os.environ, **env}
    return subprocess.run([sys.executable, "-m", "ovnav", *args], env=environment, capture_output=True,
                          text=True, timeout=120)


def test_render_writes_every_file(tmp_path):
    out = tmp_path / "view"
    result = _platform("render", "--scene", "studio", "--camera", "ovon", "--width", str(WIDTH_PX),
                       "--height", str(HEIGHT_PX), "--topdown", "--out", str(out), "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary == json.loads((out / "render.json").read_text())
    assert sorted(p.name for p in out.iterdir()) == summary["files"]

    rgb = cv2.imread(str(out / "rgb.png"), cv2.IMREAD_UNCHANGED)
    depth_mm = cv2.imread(str(out / "depth_mm.png"), cv2.IMREAD_UNCHANGED)
    category_ids = cv2.imread(str(out / "category_id.png"), cv2.IMREAD_UNCHANGED)
    assert rgb.shape == (HEIGHT_PX, WIDTH_PX, 3) and rgb.dtype == np.uint8
    assert depth_mm.dtype == np.uint16 and depth_mm.shape == (HEIGHT_PX, WIDTH_PX)
    assert 200 < np.median(depth_mm[depth_mm > 0]) < 15000, "indoor depths in millimetres"
    for name in ("depth.png", "instance.png", "category.png"):
        assert cv2.imread(str(out / name)).shape == (HEIGHT_PX, WIDTH_PX, 3)
    assert cv2.imread(str(out / "topdown.png")).ndim == 3

    visible = summary["visible_categories"]
    assert visible, "the default pose faces an object"
    counts = np.bincount(category_ids.ravel().astype(np.int64))
    for row in visible:
        assert by_id(row["category_id"]).name == row["category"]
        assert counts[row["category_id"]] == row["pixels"] == sum(i["pixels"] for i in row["instances"])
    assert sum(row["pixels"] for row in visible) == (category_ids > 0).sum()

    pose = summary["pose"]
    scene_model = mujoco.MjModel.from_xml_path(str(resolve_scene("studio")))
    assert occupancy_grid(scene_model).is_navigable(pose["x_m"], pose["y_m"])


def test_render_at_a_given_pose_and_refusals(tmp_path):
    out = tmp_path / "given"
    ok = _platform("render", "--scene", "studio", "--pose", "1.5,1.4,180", "--width", "32", "--height", "24",
                   "--out", str(out), "--json")
    assert ok.returncode == 0, ok.stderr
    pose = json.loads(ok.stdout)["pose"]
    assert abs(pose["x_m"] - 1.5) < 0.01 and abs(pose["y_m"] - 1.4) < 0.01 and abs(abs(pose["yaw_deg"]) - 180) < 0.5

    blocked = tmp_path / "blocked"
    wall = _platform("render", "--scene", "studio", "--pose=-5,-5,0", "--out", str(blocked))
    assert wall.returncode == 2 and "not navigable" in wall.stderr and "Traceback" not in wall.stderr
    assert not blocked.exists(), "nothing is written on failure"

    bad_gl = _platform("render", "--scene", "studio", "--out", str(blocked), MUJOCO_GL="vulkan")
    assert bad_gl.returncode == 2 and "egl" in bad_gl.stderr and "osmesa" in bad_gl.stderr
    assert "Traceback" not in bad_gl.stderr

    no_scene = _platform("render", "--scene", "no_such_scene", "--out", str(blocked))
    assert no_scene.returncode == 2 and "studio" in no_scene.stderr


DEFAULT_POSE_XML = """
<mujoco>
  <worldbody>
    <geom type="plane" size="6 6 .1"/>
    <geom name="north_wall" type="box" pos="0 3 1" size="3 .05 1"/>
    <geom name="south_wall" type="box" pos="0 -3 1" size="3 .05 1"/>
    <geom name="east_wall" type="box" pos="3 0 1" size=".05 3 1"/>
    <geom name="west_wall" type="box" pos="-3 0 1" size=".05 3 1"/>
    <geom name="screen" type="box" pos="1.2 0 1" size=".05 .6 1"/>
    <body name="obj:chair:hidden" pos="1.6 0 .4"><geom type="box" size=".15 .15 .4"/></body>
    <body name="obj:sofa:seen" pos="-2.4 2.2 .4"><geom type="box" size=".4 .6 .4"/></body>
  </worldbody>
</mujoco>
"""


def test_default_pose_faces_the_nearest_object_in_sight():
    from ovnav.scenes.labels import label_model
    from ovnav.sim.camera import PROFILES
    from ovnav.sim.render_cli import default_pose

    model = mujoco.MjModel.from_xml_string(DEFAULT_POSE_XML)
    grid = occupancy_grid(model)
    x_m, y_m, yaw_rad = default_pose(grid, model, label_model(model), PROFILES["ovon"])
    assert grid.is_navigable(x_m, y_m)
    assert np.hypot(x_m - 1.6, y_m) < np.hypot(x_m + 2.4, y_m - 2.2), "the hidden chair is the nearer object"
    to_sofa_rad = np.arctan2(2.2 - y_m, -2.4 - x_m)
    yaw_error_rad = np.angle(np.exp(1j * (yaw_rad - to_sofa_rad)))
    assert abs(yaw_error_rad) < 1e-6, "it faces the sofa, not the chair behind the screen"
