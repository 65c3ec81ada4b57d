"""The seeded procedural apartment generator.

``generate(seed, rooms)`` draws a floor plan (``layout``), furnishes it (``furnishing``), writes the
MJCF (walls with doorways and lintels, per-room floor and a ceiling, lights, labelled static object
bodies) and then keeps only what a robot of radius 0.17 m can use: objects whose nearest navigable
cell of the main connected free space is farther than ``REACH_M`` are dropped, and so are
free-standing objects that cut a room off, until every room and every object is reachable. All
randomness comes from ``numpy.random.default_rng(seed)`` and every number is written with fixed
formatting, so one seed gives byte-identical files.

Scene layout: the floor is a plane (collision) with a thin non-colliding coloured tile per room on
top; walls are 2.5 m high boxes, with non-colliding paint and windows on their faces (``decor``); the ceiling is one non-colliding box named ``ceiling`` in geom group 1;
objects are bodies ``obj:<category>:<n>`` without joints.
"""

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ovnav.atomic_io import write_bytes_atomic
from ovnav.scenes import decor, layout
from ovnav.scenes.furnishing import furnish
from ovnav.scenes.labels import label_model, object_name
from ovnav.scenes.mjcf import MeshAssets, fmt, object_body, sub, to_bytes
from ovnav.scenes.occupancy import occupancy_grid, object_reach_m
from ovnav.scenes.objects import FLOOR, pick
from ovnav.scenes.placement import Placed

REACH_M = 1.0
"""An object must have a navigable cell of the main component within this distance of its footprint."""
_FLOORS = {
    "wood": ((0.62, 0.46, 0.30), (0.55, 0.40, 0.26), (0.48, 0.34, 0.22), (0.74, 0.60, 0.44)),
    "tiles": ((0.85, 0.85, 0.82), (0.70, 0.72, 0.74), (0.55, 0.35, 0.28), (0.30, 0.32, 0.36)),
    "carpet": ((0.50, 0.45, 0.40), (0.35, 0.38, 0.45), (0.55, 0.50, 0.58), (0.42, 0.48, 0.40)),
}
_ROOM_FLOOR = {"living": ("wood", "carpet"), "bedroom": ("wood", "carpet"), "study": ("wood", "carpet"),
               "kitchen": ("tiles",), "bathroom": ("tiles",)}
_WALLS = ((0.92, 0.90, 0.85), (0.85, 0.88, 0.90), (0.90, 0.85, 0.78), (0.80, 0.84, 0.78), (0.95, 0.95, 0.95))


@dataclass(frozen=True)
class GeneratedScene:
    """A generated apartment: the MJCF bytes and the files it references."""

    name: str
    xml: bytes
    files: dict[str, bytes]
    """Relative path (``assets/<mesh>.stl``) -> bytes."""
    rooms: tuple[str, ...]
    """Room kinds."""
    objects: int
    plan: layout.FloorPlan


def _materials(asset: ET.Element, plan: layout.FloorPlan, rng: np.random.Generator) -> list[str]:
    """Floor textures per room and the wall material; returns the floor material name of each room."""
    names = []
    for index, room in enumerate(plan.rooms):
        style = pick(rng, _ROOM_FLOOR[room.kind])
        base = np.asarray(pick(rng, _FLOORS[style])) + rng.uniform(-0.04, 0.04, 3)
        contrast = {"wood": 0.06, "tiles": 0.12, "carpet": 0.03}[style]
        texture = f"floor_{index}"
        if style == "carpet":
            sub(asset, "texture", name=texture, type="2d", builtin="flat", rgb1=fmt(base), rgb2=fmt(base - contrast),
                mark="random", random="0.15", markrgb=fmt(base - contrast), width="64", height="64")
            repeat = (4, 4)
        else:
            sub(asset, "texture", name=texture, type="2d", builtin="checker", rgb1=fmt(base),
                rgb2=fmt(base - contrast), width="64", height="64")
            repeat = (room.rect.width * (1.0 if style == "tiles" else 3.0), room.rect.depth)
        sub(asset, "material", name=f"floor_{index}", texture=texture, texrepeat=fmt(repeat), reflectance="0")
        names.append(f"floor_{index}")
    wall = np.asarray(pick(rng, _WALLS)) + rng.uniform(-0.03, 0.03, 3)
    sub(asset, "material", name="wall", rgba=fmt(np.clip(wall, 0, 1), 1.0))
    sub(asset, "material", name="ceiling", rgba="0.96 0.96 0.95 1")
    decor.materials(asset)
    return names


def _structure(world: ET.Element, plan: layout.FloorPlan, floors: list[str], placed: list[Placed],
               rng: np.random.Generator) -> None:
    b = plan.bounds
    sub(world, "light", name="sun", directional="true", pos=fmt(b.width / 2, b.depth / 2, 5), dir="0 0 -1",
        diffuse=fmt(rng.uniform(0.15, 0.25, 1).repeat(3)), specular="0 0 0", castshadow="false")
    for index, room in enumerate(plan.rooms):
        r = room.rect
        warm = rng.uniform(0.0, 0.08)
        level = rng.uniform(0.45, 0.65)
        sub(world, "light", name=f"light_{index}", pos=fmt((r.x0 + r.x1) / 2, (r.y0 + r.y1) / 2, 2.3),
            dir="0 0 -1", diffuse=fmt(level + warm, level, level - warm), specular="0.05 0.05 0.05",
            attenuation="1 0.08 0", castshadow="false")
    sub(world, "geom", name="floor", type="plane", size=fmt(b.width / 2 + 1, b.depth / 2 + 1, 0.05),
        pos=fmt(b.width / 2, b.depth / 2, 0), rgba="0.3 0.3 0.3 1")
    for index, room in enumerate(plan.rooms):
        r = room.rect
        sub(world, "geom", name=f"floor_{index}_{room.kind}", type="box",
            size=fmt(r.width / 2, r.depth / 2, 0.0015), pos=fmt((r.x0 + r.x1) / 2, (r.y0 + r.y1) / 2, 0.0015),
            material=floors[index], contype="0", conaffinity="0")
    for w_index, wall in enumerate(plan.walls):
        for p_index, (centre, half) in enumerate(layout.wall_boxes(wall)):
            sub(world, "geom", name=f"wall_{w_index}_{p_index}", type="box", size=fmt(half), pos=fmt(centre),
                material="wall")
    decor.paint(world, plan, rng)
    decor.windows(world, plan, placed, rng)
    t = layout.WALL_THICKNESS_M
    sub(world, "geom", name="ceiling", type="box", size=fmt(b.width / 2 + t, b.depth / 2 + t, 0.025),
        pos=fmt(b.width / 2, b.depth / 2, layout.WALL_HEIGHT_M + 0.025), material="ceiling",
        contype="0", conaffinity="0", group="1")


def _document(name: str, plan: layout.FloorPlan, placed: list[Placed], seed: int) -> tuple[bytes, dict[str, bytes]]:
    rng = np.random.default_rng([seed, 1])
    root = ET.Element("mujoco", {"model": name})
    sub(root, "compiler", angle="degree")
    visual = sub(root, "visual")
    sub(visual, "quality", shadowsize="0", offsamples="0")
    sub(visual, "headlight", ambient="0.35 0.35 0.35", diffuse="0.3 0.3 0.3", specular="0 0 0")
    sub(root, "default").append(ET.Element("geom", {"condim": "3", "friction": "0.8 0.02 0.001"}))
    asset = sub(root, "asset")
    floors = _materials(asset, plan, rng)
    world = sub(root, "worldbody")
    _structure(world, plan, floors, placed, rng)
    meshes = MeshAssets()
    for p, instance in zip(placed, _instances(placed)):
        object_body(world, p.model, instance, p.pos_m, p.yaw_deg, meshes)
    meshes.write_assets(asset)
    kinds = ", ".join(room.kind for room in plan.rooms)
    comment = f"generated by 'platform scenes generate' with seed {seed}: {len(plan.rooms)} rooms ({kinds}), " \
              f"{len(placed)} objects; labels follow obj:<category>:<instance>"
    return to_bytes(root, comment), meshes.files()


def _instances(placed: list[Placed]) -> list[int]:
    """Per-category running instance numbers of the placed objects (0, 1, ... per category)."""
    counts: dict[str, int] = {}
    numbers = []
    for p in placed:
        key = p.model.category.key
        numbers.append(counts.get(key, 0))
        counts[key] = numbers[-1] + 1
    return numbers


def compile_bytes(xml: bytes, files: dict[str, bytes]) -> mujoco.MjModel:
    """Compile an MJCF document whose referenced files are given in memory."""
    return mujoco.MjModel.from_xml_string(xml.decode("utf-8"), assets=files)


def _prune(plan: layout.FloorPlan, placed: list[Placed]) -> list[Placed] | None:
    """One pruning round: the objects to keep, or None when everything is reachable already."""
    xml, files = _document("check", plan, placed, 0)
    model = compile_bytes(xml, files)
    grid = occupancy_grid(model)
    main = grid.largest_component()
    reach = object_reach_m(grid, model, label_model(model), main)
    names = [object_name(p.model.category, n) for p, n in zip(placed, _instances(placed))]
    bad = {i for i, name in enumerate(names) if reach[name] > REACH_M}
    rooms_cut = [k for k, room in enumerate(plan.rooms) if not _room_reached(grid, main, room)]
    if not bad and not rooms_cut:
        return None
    if rooms_cut:
        candidates = [i for i, p in enumerate(placed) if p.room in rooms_cut and p.model.placement == FLOOR]
        if candidates:
            bad.add(max(candidates, key=lambda i: float(np.prod(placed[i].model.size_m[:2]))))
    keep = _without(placed, bad)
    return keep if len(keep) < len(placed) else None


def _room_reached(grid, main: np.ndarray, room: layout.Room) -> bool:
    inner = room.interior
    r0, c0 = grid.world_to_cell(inner.x0, inner.y0)
    r1, c1 = grid.world_to_cell(inner.x1, inner.y1)
    return bool(main[max(r0, 0):r1 + 1, max(c0, 0):c1 + 1].any())


def _without(placed: list[Placed], drop: set[int]) -> list[Placed]:
    """``placed`` without ``drop`` and without whatever stood on a dropped object, supports re-indexed."""
    dropped = set(drop)
    changed = True
    while changed:
        changed = False
        for i, p in enumerate(placed):
            if i not in dropped and p.support in dropped:
                dropped.add(i)
                changed = True
    new_index = {}
    keep = []
    for i, p in enumerate(placed):
        if i in dropped:
            continue
        new_index[i] = len(keep)
        keep.append(p)
    return [Placed(p.model, p.pos_m, p.yaw_deg, p.room, None if p.support is None else new_index[p.support])
            for p in keep]


def generate(seed: int, rooms: int | None = None) -> GeneratedScene:
    """The apartment of ``seed`` with ``rooms`` rooms (3..6; default drawn from the seed)."""
    rng = np.random.default_rng(seed)
    count = int(rng.integers(3, 7)) if rooms is None else rooms
    plan = layout.floor_plan(rng, count)
    placed = furnish(plan, rng)
    for _ in range(len(placed) + 1):
        kept = _prune(plan, placed)
        if kept is None:
            break
        placed = kept
    name = f"apartment_{seed}"
    xml, files = _document(name, plan, placed, seed)
    return GeneratedScene(name, xml, files, tuple(r.kind for r in plan.rooms), len(placed), plan)


def write_scene(scene: GeneratedScene, out_dir: str | Path) -> Path:
    """Write ``<out_dir>/<name>.xml`` and its mesh files (each via a temporary file and a rename)."""
    out_dir = Path(out_dir)
    for relative, data in {**scene.files, f"{scene.name}.xml": scene.xml}.items():
        write_bytes_atomic(out_dir / relative, data)
    return out_dir / f"{scene.name}.xml"
