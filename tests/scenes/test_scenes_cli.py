"""``platform scenes`` end to end: clear failures without tracebacks, and the mesh import round trip."""

import json
import subprocess
import sys

import trimesh

from ovnav.cli import main
from ovnav.scenes.generator import generate

SCENE_OK = """<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 .05"/>
    <geom type="box" size="2 .05 1" pos="0 -2 1"/> <geom type="box" size="2 .05 1" pos="0 2 1"/>
    <geom type="box" size=".05 2 1" pos="-2 0 1"/> <geom type="box" size=".05 2 1" pos="2 0 1"/>
    {body}
  </worldbody>
</mujoco>
"""
CHAIR = '<body name="obj:chair:0" pos="0 0 0"><geom type="box" size=".22 .22 .45" pos="0 0 .45"/></body>'


def platform(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ovnav", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


def assert_clean_failure(result, *needles):
    output = result.stdout + result.stderr
    assert result.returncode != 0, output
    assert "Traceback" not in output, output
    for needle in needles:
        assert needle in output, (needle, output)


def test_check_reports_each_kind_of_bad_input(tmp_path):
    good = tmp_path / "good.xml"
    good.write_text("<!-- MuJoCo accepts '--' in comments (view with --mjcf) -->\n" + SCENE_OK.format(body=CHAIR))
    malformed = tmp_path / "malformed.xml"
    malformed.write_text(SCENE_OK.format(body=CHAIR).replace("</worldbody>", "</world>"))
    missing = tmp_path / "missing_asset.xml"
    missing.write_text(SCENE_OK.format(body='<body name="obj:vase:0"><geom type="mesh" mesh="v"/></body>').replace(
        "<worldbody>", '<asset><mesh name="v" file="no_such_vase.stl"/></asset><worldbody>'))
    unknown = tmp_path / "unknown_category.xml"
    unknown.write_text(SCENE_OK.format(body=CHAIR.replace("obj:chair:0", "obj:spaceship:0")))
    lookalike = tmp_path / "lookalike.xml"
    lookalike.write_text(SCENE_OK.format(body=CHAIR.replace("obj:chair:0", "object_chair_0")))
    forgot = tmp_path / "forgot_label.xml"
    forgot.write_text(SCENE_OK.format(body=CHAIR + CHAIR.replace("obj:chair:0", "sofa_2").replace("0 0 0", "1 1 0")))
    boxed_in = tmp_path / "boxed_in.xml"
    boxed_in.write_text(SCENE_OK.format(body=CHAIR.replace('pos="0 0 0"', 'pos="1.7 0 0"')
                                        + '<geom type="box" size=".05 2 1" pos=".2 0 1"/>'))  # no door

    expected = {good: [], malformed: ["line", "malformed XML"],
                missing: ["no_such_vase.stl", "missing"],
                unknown: ["spaceship", "platform scenes list --categories"],
                lookalike: ["object_chair_0", "obj:<category>:<instance>"],
                forgot: ["'sofa_2'", "not labelled", "obj:sofa:<instance>"], boxed_in: ["obj:chair:0", "reach"],
                tmp_path / "nowhere.xml": ["neither a file nor a shipped scene"]}
    result = platform("scenes", "check", *map(str, expected), "--json")
    assert result.returncode == 1 and "Traceback" not in result.stdout + result.stderr
    reports = {r["path"]: r for r in json.loads(result.stdout)["files"]}
    for path, needles in expected.items():
        report = next(r for p, r in reports.items() if p.endswith(path.name))
        assert report["ok"] == (not needles), report
        text = " ".join(report["problems"])
        for needle in needles:
            assert needle in text, (path.name, needle, text)
        if needles and path.name != "nowhere.xml":
            assert path.name in text or report["path"].endswith(path.name)
    text = platform("scenes", "check", str(good), str(malformed))
    assert_clean_failure(text, "ok    ", "FAIL  ", "malformed.xml", "1 of 2 scene files clean")
    assert platform("scenes", "check", str(good)).returncode == 0


def in_process(capsys, *args):
    """Run ``platform ARGS`` through ``ovnav.cli.main`` (as the console script does); (status, out, err)."""
    status = main(list(args))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_list_and_categories_json(capsys):
    status, out, _ = in_process(capsys, "scenes", "list", "--json")
    listing = json.loads(out)
    assert status == 0 and {"studio", "apartment_0"} <= {s["name"] for s in listing["scenes"]}
    assert len(listing["categories_covered"]) == 48
    categories = json.loads(in_process(capsys, "scenes", "list", "--categories", "--json")[1])
    sofa = next(c for c in categories if c["name"] == "sofa")
    assert "couch" in sofa["synonyms"] and sofa["split"] == "seen"
    assert any(c["split"] == "unseen" for c in categories)


def test_generate_cli_writes_the_generator_bytes(tmp_path, capsys):
    result = platform("scenes", "generate", "--seed", "3", "--rooms", "3", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    scene = generate(3, rooms=3)
    assert (tmp_path / "apartment_3.xml").read_bytes() == scene.xml
    for relative, data in scene.files.items():
        assert (tmp_path / relative).read_bytes() == data
    status, _, err = in_process(capsys, "scenes", "generate", "--seed", "1", "--rooms", "9", "--out", str(tmp_path))
    assert status == 2 and "--rooms must be between 3 and 6" in err


def test_import_round_trip(tmp_path, capsys):
    top = trimesh.creation.box([1.2, 0.8, 0.04]).apply_translation([0, 0, 0.73])
    legs = [trimesh.creation.box([0.05, 0.05, 0.71]).apply_translation([sx * 0.55, sy * 0.35, 0.355])
            for sx in (-1, 1) for sy in (-1, 1)]
    source = tmp_path / "my table.obj"
    trimesh.util.concatenate([top, *legs]).apply_scale(100.0).export(source)
    scene_dir = tmp_path / "scene"
    result = platform("scenes", "import", str(source), "--category", "dining table", "--scale", "0.01",
                      "--out", str(scene_dir), "--pos", "0.5,0.5,30", "--json")
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert info["body"] == "obj:table:my_table"
    assert [round(v, 3) for v in info["size_m"]] == [1.2, 0.8, 0.75]
    assert info["hulls"] >= 2
    room = scene_dir / "room.xml"
    room.write_text(SCENE_OK.format(body="").replace("<worldbody>", '<include file="table_my_table.xml"/><worldbody>'))
    checked = platform("scenes", "check", str(room), "--json")
    assert checked.returncode == 0, checked.stdout
    assert json.loads(checked.stdout)["files"][0]["objects"] == 1
    status, _, err = in_process(capsys, "scenes", "import", str(source), "--category", "spaceship")
    assert status == 2 and "spaceship" in err and "chair" in err
    status, _, err = in_process(capsys, "scenes", "import", str(tmp_path / "none.glb"), "--category", "sofa")
    assert status == 2 and "none.glb" in err
