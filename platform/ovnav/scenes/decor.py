"""Decoration on the wall faces of a generated apartment: per-room paint and windows.

Everything here is thin and non-colliding (``contype = conaffinity = 0``) and unlabelled, so it
changes what the camera sees but not the physics, the occupancy grid or the segmentation classes.
Paint is a 2 mm layer on a room's wall faces; a window is a bright pane 2-6 mm in front of the wall
with a sill, only on outer walls and only where no object taller than the sill stands in front.
"""

import xml.etree.ElementTree as ET

import numpy as np

from ovnav.scenes import layout
from ovnav.scenes.mjcf import fmt, sub
from ovnav.scenes.objects import FLAT, HUNG, pick
from ovnav.scenes.placement import Placed

PAINT_M = 0.002
"""Thickness of the paint layer."""
PANE_M = 0.004
"""Thickness of a window pane, which starts where the paint ends."""
_PAINTS = ((0.80, 0.86, 0.92), (0.93, 0.86, 0.74), (0.78, 0.88, 0.80), (0.95, 0.82, 0.80), (0.85, 0.80, 0.90),
           (0.98, 0.96, 0.86), (0.70, 0.74, 0.78))
_INWARD = {"north": -1.0, "south": 1.0, "east": -1.0, "west": 1.0}
"""Sign of the direction from a wall face into its room, along y (north, south) or x (east, west)."""


def materials(asset: ET.Element) -> None:
    """The materials decoration uses (no randomness)."""
    sub(asset, "material", name="window", rgba="0.55 0.72 0.9 1", emission="0.3", specular="0.3")
    sub(asset, "material", name="sill", rgba="0.95 0.95 0.93 1")


def _wall_box(side: str, face: float, along: float, length: float, offset: float, thickness: float,
              z0: float, z1: float) -> tuple[tuple, tuple]:
    """(centre, half size) of a box on a wall face: ``offset`` m into the room, ``thickness`` deep."""
    perp = face + _INWARD[side] * (offset + thickness / 2)
    half_z, mid_z = (z1 - z0) / 2, (z0 + z1) / 2
    if side in ("north", "south"):
        return (along, perp, mid_z), (length / 2, thickness / 2, half_z)
    return (perp, along, mid_z), (thickness / 2, length / 2, half_z)


def paint(world: ET.Element, plan: layout.FloorPlan, rng: np.random.Generator) -> None:
    """Give about half of the rooms their own wall colour."""
    for index, room in enumerate(plan.rooms):
        if rng.random() < 0.5:
            continue
        colour = np.clip(np.asarray(pick(rng, _PAINTS)) + rng.uniform(-0.03, 0.03, 3), 0, 1)
        for side, face, solid in layout.room_sides(plan, room, min_length_m=0.01):
            for k, (a, b) in enumerate(solid):
                centre, half = _wall_box(side, face, (a + b) / 2, b - a, 0.0, PAINT_M, 0.0, layout.WALL_HEIGHT_M)
                sub(world, "geom", name=f"paint_{index}_{side}_{k}", type="box", size=fmt(half), pos=fmt(centre),
                    rgba=fmt(colour, 1.0), contype="0", conaffinity="0")


def _outer(plan: layout.FloorPlan, room: layout.Room, side: str) -> bool:
    r, b = room.rect, plan.bounds
    return {"north": r.y1 == b.y1, "south": r.y0 == b.y0, "east": r.x1 == b.x1, "west": r.x0 == b.x0}[side]


def _blocked(placed: list[Placed], room_index: int, side: str, face: float, lo: float, hi: float,
             sill_m: float) -> bool:
    """Whether an object stands in front of (or hangs on) the wall stretch ``lo .. hi``."""
    for p in placed:
        if p.room != room_index or p.model.placement == FLAT:
            continue
        corners = p.corners()
        along = corners[:, 0] if side in ("north", "south") else corners[:, 1]
        perp = corners[:, 1] if side in ("north", "south") else corners[:, 0]
        if along.max() <= lo or along.min() >= hi:
            continue
        distance = float(np.min(np.abs(perp - face)))
        if p.model.placement == HUNG and distance < 0.2:
            return True
        if distance < 0.7 and p.z_range[1] > sill_m - 0.05:
            return True
    return False


def windows(world: ET.Element, plan: layout.FloorPlan, placed: list[Placed], rng: np.random.Generator) -> None:
    """Up to two windows per room on its outer walls, where nothing tall stands in front."""
    for index, room in enumerate(plan.rooms):
        small = room.kind == "bathroom"
        count = 0
        for side, face, solid in layout.room_sides(plan, room, min_length_m=1.0):
            if count >= 2 or not _outer(plan, room, side) or rng.random() < 0.4:
                continue
            width = rng.uniform(0.5, 0.7) if small else rng.uniform(0.8, 1.6)
            sill = rng.uniform(1.3, 1.5) if small else rng.uniform(0.85, 1.0)
            top = rng.uniform(2.0, 2.15)
            for _ in range(8):
                a, b = solid[int(rng.integers(len(solid)))]
                if b - a < width + 0.4:
                    continue
                along = rng.uniform(a + width / 2 + 0.2, b - width / 2 - 0.2)
                if _blocked(placed, index, side, face, along - width / 2 - 0.1, along + width / 2 + 0.1, sill):
                    continue
                name = f"window_{index}_{count}"
                centre, half = _wall_box(side, face, along, width, PAINT_M, PANE_M, sill, top)
                sub(world, "geom", name=f"{name}_pane", type="box", size=fmt(half), pos=fmt(centre),
                    material="window", contype="0", conaffinity="0")
                centre, half = _wall_box(side, face, along, width + 0.1, PAINT_M, 0.05, sill - 0.03, sill)
                sub(world, "geom", name=f"{name}_sill", type="box", size=fmt(half), pos=fmt(centre),
                    material="sill", contype="0", conaffinity="0")
                count += 1
                break
