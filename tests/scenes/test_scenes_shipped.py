"""Every shipped scene compiles, steps 1 s without a MuJoCo warning and passes the scene check."""

import mujoco
import pytest

from ovnav.errors import UserError
from ovnav.paths import SCENES_DIR
from ovnav.scenes.checks import check_scene, penetrations
from ovnav.scenes.generator import generate
from ovnav.scenes.library import resolve_scene, shipped_scenes

SCENES = shipped_scenes()


def test_shipped_scenes_exist():
    names = [p.stem for p in SCENES]
    assert "studio" in names
    assert sum(name.startswith("apartment_") for name in names) >= 4


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_scene_steps_one_second_without_warnings(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    for _ in range(int(round(1.0 / model.opt.timestep))):
        mujoco.mj_step(model, data)
    assert list(data.warning.number) == [0] * len(data.warning.number)


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_scene_passes_check_and_objects_do_not_interpenetrate(path):
    report = check_scene(path)
    assert report["ok"], report["problems"]
    assert report["objects"] >= 10
    assert report["notes"] == [] and penetrations(path) == []


@pytest.mark.parametrize("seed", range(6))
def test_shipped_apartments_are_the_generator_output(seed):
    """Regenerate with 'platform scenes generate --seed N --out scenes' after changing the generator."""
    scene = generate(seed)
    assert (SCENES_DIR / f"apartment_{seed}.xml").read_bytes() == scene.xml
    for relative, data in scene.files.items():
        assert (SCENES_DIR / relative).read_bytes() == data


def test_resolve_scene_by_name_and_path():
    assert resolve_scene("apartment_0") == SCENES[[p.stem for p in SCENES].index("apartment_0")]
    assert resolve_scene(str(SCENES[0])) == SCENES[0].resolve()
    with pytest.raises(UserError, match="apartment_0"):
        resolve_scene("no_such_scene")
