"""Checks of a scene file: what ``platform scenes check`` runs, one function per check.

Each check returns a list of problems (human sentences naming the element and how to fix it); an
empty list means the check passed. ``load_scene`` turns every way a file can fail to load into a
``UserError`` that names the file, the element and the fix.
"""

import re
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET

import mujoco
import numpy as np

from ovnav.errors import UserError
from ovnav.scenes import vocabulary
from ovnav.scenes.labels import OBJECT_PREFIX, SceneLabels, label_model
from ovnav.scenes.occupancy import OccupancyGrid, object_reach_m, occupancy_grid

STEP_S = 1.0
REACH_M = 1.0
PENETRATION_M = 0.001
_WARNINGS = {int(getattr(mujoco.mjtWarning, name)): name for name in dir(mujoco.mjtWarning)
             if name.startswith("mjWARN_")}
_LABEL_LIKE = re.compile(r"^(obj|object)[:_\-.]", re.IGNORECASE)
_MISSING_FILE = re.compile(r"resource not found|could not open file|error opening file|no such file", re.IGNORECASE)
_XML_ERROR = re.compile(r"XML (parse )?error", re.IGNORECASE)
_TRAILING_INDEX = re.compile(r"[\s_\-.:]*\d+$")


@dataclass(frozen=True)
class LoadedScene:
    """A compiled scene with its labels."""

    path: Path
    model: mujoco.MjModel
    labels: SceneLabels


def _xml_error(path: Path) -> str | None:
    """A message naming the line and column of a malformed XML file, or None when Python's (stricter)
    parser accepts it."""
    try:
        ET.parse(path)
    except ET.ParseError as err:
        line, column = err.position
        return (f"{path}: malformed XML at line {line}, column {column} ({err.msg}); fix the markup there "
                "(every tag closed, attribute values quoted)")
    return None


def load_scene(path: str | Path) -> LoadedScene:
    """Compile ``path`` and label its objects; raises ``UserError`` saying what to fix."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: no such scene file; give the path of an MJCF .xml file")
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:
        text = " ".join(str(err).split())
        if _MISSING_FILE.search(text):
            raise UserError(f"{path}: MuJoCo cannot compile it: {text}; a referenced file (mesh, texture, include) "
                            "is missing: check its file= path, which is relative to the scene file (or to "
                            "meshdir/texturedir)") from None
        if _XML_ERROR.search(text):
            raise UserError(_xml_error(path) or f"{path}: malformed XML ({text}); fix the markup there "
                            "(every tag closed, attribute values quoted)") from None
        raise UserError(f"{path}: MuJoCo cannot compile it: {text}; fix that element") from None
    labels = label_model(model, source=str(path))
    return LoadedScene(path, model, labels)


def warnings_after_steps(model: mujoco.MjModel, duration_s: float = STEP_S) -> list[str]:
    """Step the scene alone for ``duration_s``; one problem per MuJoCo warning that fired."""
    data = mujoco.MjData(model)
    steps = max(1, int(round(duration_s / model.opt.timestep)))
    for _ in range(steps):
        mujoco.mj_step(model, data)
    problems = []
    for index, count in enumerate(data.warning.number):
        if count > 0:
            name = _WARNINGS.get(index, f"warning {index}")
            problems.append(f"MuJoCo raised {name} {int(count)} times while stepping {duration_s:g} s "
                            f"(first info {int(data.warning.lastinfo[index])}); fix the model (e.g. overlapping "
                            "free bodies, bad inertias, too many contacts)")
    if not np.all(np.isfinite(data.qpos)):
        problems.append("the simulation diverged (NaN positions) within 1 s; check masses, inertias and joints")
    return problems


def unlabelled_lookalikes(model: mujoco.MjModel) -> list[str]:
    """Bodies and geoms whose names look like labels but do not follow ``obj:<category>:<instance>``, and
    unlabelled ones named after a category (``sofa_2``, ``kitchen counter``), which would stay background."""
    problems = []
    for kind, count in ((mujoco.mjtObj.mjOBJ_BODY, model.nbody), (mujoco.mjtObj.mjOBJ_GEOM, model.ngeom)):
        what = "body" if kind == mujoco.mjtObj.mjOBJ_BODY else "geom"
        for index in range(count):
            name = mujoco.mj_id2name(model, kind, index) or ""
            if not name or name.startswith(OBJECT_PREFIX):
                continue
            if _LABEL_LIKE.match(name):
                problems.append(f"{what} {name!r} looks like an object label but does not start with "
                                f"'{OBJECT_PREFIX}'; rename it 'obj:<category>:<instance>' (e.g. 'obj:chair:0')")
                continue
            category = vocabulary.resolve(_TRAILING_INDEX.sub("", name))
            if category is not None and not _inside_label(model, kind, index):
                problems.append(f"{what} {name!r} is named like a {category.name!r} but is not labelled, so it "
                                f"counts as background; rename it 'obj:{category.key}:<instance>' (or rename it "
                                "so it does not name a category if it is scenery)")
    return problems


def _inside_label(model: mujoco.MjModel, kind: int, index: int) -> bool:
    """Whether a body or geom already belongs to a labelled body (a part of an object)."""
    body = int(model.geom_bodyid[index]) if kind == mujoco.mjtObj.mjOBJ_GEOM else int(model.body_parentid[index])
    while body > 0:
        if (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body) or "").startswith(OBJECT_PREFIX):
            return True
        body = int(model.body_parentid[body])
    return False


def unreachable_objects(model: mujoco.MjModel, labels: SceneLabels, grid: OccupancyGrid,
                        reach_m: float = REACH_M) -> list[str]:
    """Objects with no navigable cell of the main connected free space within ``reach_m``."""
    reach = object_reach_m(grid, model, labels)
    return [f"object {name!r} is {distance:.2f} m from the nearest cell a {grid.robot_radius_m:g} m robot can "
            f"reach (limit {reach_m:g} m); move it out of its corner or widen the way to it"
            for name, distance in reach.items() if distance > reach_m]


def penetrations(path: str | Path, tolerance_m: float = PENETRATION_M) -> list[tuple[str, str, float]]:
    """(geom or body name, other, depth m) for object geoms that interpenetrate anything by more than
    ``tolerance_m``, found by giving every labelled top-level body a free joint and running collision."""
    spec = mujoco.MjSpec.from_file(str(path))
    for body in spec.worldbody.bodies:
        if body.name.startswith(OBJECT_PREFIX) and not body.joints:
            body.add_freejoint()
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    found = []
    for contact in data.contact[: data.ncon]:
        if contact.dist < -tolerance_m:
            names = []
            for geom in contact.geom:
                body = model.body(model.geom_bodyid[geom]).name
                names.append(body or model.geom(geom).name or f"geom {geom}")
            found.append((names[0], names[1], float(-contact.dist)))
    return found


def check_scene(path: str | Path) -> dict:
    """Run every check on one file; ``{"path", "ok", "problems", "notes", "objects", "categories", ...}``.

    ``notes`` lists objects that interpenetrate (a pillow sunk into a bed may be intended, so it does
    not fail the check).
    """
    path = Path(path)
    try:
        scene = load_scene(path)
    except UserError as err:
        return {"path": str(path), "ok": False, "problems": [str(err)], "notes": [], "objects": 0, "categories": 0}
    problems = warnings_after_steps(scene.model)
    problems += unlabelled_lookalikes(scene.model)
    if not scene.labels.instances:
        problems.append("no labelled object; name object bodies 'obj:<category>:<instance>' "
                        "(see scenes/README.md)")
        grid_summary = {}
    else:
        grid = occupancy_grid(scene.model)
        main = grid.largest_component()
        if not main.any():
            problems.append("no floor a 0.17 m robot can stand on: the occupancy grid spans the scene's "
                            "collidable geoms, so enclose the floor with walls; the floor must be a plane at z = 0 "
                            "or boxes or meshes whose top is at z = 0 (height fields are not supported), with at "
                            "least 0.34 m between obstacles")
        else:
            problems += unreachable_objects(scene.model, scene.labels, grid)
        grid_summary = {"navigable_m2": float(main.sum() * grid.resolution_m ** 2)}
    notes = [f"{a!r} and {b!r} interpenetrate by {depth * 1000:.0f} mm" for a, b, depth in _overlaps(path)]
    return {"path": str(path), "ok": not problems, "problems": problems, "notes": notes,
            "objects": len(scene.labels.instances),
            "categories": len({i.category.key for i in scene.labels.instances}), **grid_summary}


def _overlaps(path: Path) -> list[tuple[str, str, float]]:
    """Interpenetrating object pairs, each once with its deepest contact (reported, not a failure)."""
    deepest: dict[tuple[str, str], float] = {}
    for a, b, depth in penetrations(path):
        key = tuple(sorted((a, b)))
        deepest[key] = max(depth, deepest.get(key, 0.0))
    return [(a, b, depth) for (a, b), depth in sorted(deepest.items())]
