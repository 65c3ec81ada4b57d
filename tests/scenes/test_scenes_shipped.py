"""Every shipped scene compiles, steps 1 s without a MuJoCo warning and passes the scene check."""

import mujoco
import pytest

from ovnav.errors import UserError
from ovnav.nav.generate import scene_names
from ovnav.paths import SCENES_DIR
from ovnav.scenes.checks import check_scene, penetrations
from ovnav.scenes.generator import generate
from ovnav.scenes.library import resolve_scene, shipped_names, shipped_scenes

SCENES = shipped_scenes()
TRAIN_ONLY = sorted((SCENES_DIR / "train").glob("*.xml"), key=lambda p: int(p.stem.split("_")[1]))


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


def test_training_only_apartments_are_generator_output_and_go_by_their_name_under_scenes():
    """'platform scenes generate --seed N --out scenes/train' for N in 6..29 and 34..65 (30..33 are dev)."""
    seeds = [*range(6, 30), *range(34, 66)]
    assert [p.stem for p in TRAIN_ONLY] == [f"apartment_{seed}" for seed in seeds]
    for path in (TRAIN_ONLY[0], TRAIN_ONLY[23], TRAIN_ONLY[-1]):  # all 56 would take about 80 s
        scene = generate(int(path.stem.split("_")[1]))
        assert path.read_bytes() == scene.xml
        for relative, data in scene.files.items():
            assert (path.parent / relative).read_bytes() == data
    assert resolve_scene("train/apartment_6") == TRAIN_ONLY[0]
    assert scene_names([str(SCENES_DIR / "train")])[:2] == ["train/apartment_10", "train/apartment_11"]
    assert scene_names([str(TRAIN_ONLY[0])]) == ["train/apartment_6"]
    assert not any(name.startswith("train") for name in shipped_names())
    with pytest.raises(UserError, match="neither a file nor a shipped scene"):
        resolve_scene("../scenes/apartment_0")


@pytest.mark.parametrize("folder, seeds", [("dev", range(30, 34)), ("test", range(66, 72)), ("test2", range(72, 78)),
                                          ("test3", range(78, 84)), ("test4", range(84, 90)),
                                          ("test5", range(90, 96))])
def test_dev_and_test_apartments_are_generator_output_and_go_by_their_name_under_scenes(folder, seeds):
    """'platform scenes generate --seed N --out scenes/dev' for N in 30..33 (model selection only),
    '--out scenes/test' for N in 66..71, '--out scenes/test2' for N in 72..77, '--out scenes/test3' for N in
    78..83, '--out scenes/test4' for N in 84..89 and '--out scenes/test5' for N in 90..95 (final checks only)."""
    paths = sorted((SCENES_DIR / folder).glob("*.xml"), key=lambda p: int(p.stem.split("_")[1]))
    assert [p.stem for p in paths] == [f"apartment_{seed}" for seed in seeds]
    scene = generate(seeds[0])
    assert paths[0].read_bytes() == scene.xml
    for relative, data in scene.files.items():
        assert (paths[0].parent / relative).read_bytes() == data
    assert resolve_scene(f"{folder}/apartment_{seeds[0]}") == paths[0]
    assert not any(name.startswith(folder) for name in shipped_names())


def test_resolve_scene_by_name_and_path():
    assert resolve_scene("apartment_0") == SCENES[[p.stem for p in SCENES].index("apartment_0")]
    assert resolve_scene(str(SCENES[0])) == SCENES[0].resolve()
    with pytest.raises(UserError, match="apartment_0"):
        resolve_scene("no_such_scene")
