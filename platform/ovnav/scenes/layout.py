"""Apartment floor plans: a rectangle split recursively into rooms, with a doorway in every split wall.

Each split runs across the whole rectangle it divides, so the interior walls are exactly the split
lines; one doorway per split line joins the two halves, which makes every room reachable from every
other. Coordinates are metres with the apartment's outer wall centre lines at x = 0 .. width and
y = 0 .. depth; walls are ``WALL_THICKNESS_M`` thick, centred on their line.
"""

from dataclasses import dataclass

import numpy as np

WALL_THICKNESS_M = 0.1
WALL_HEIGHT_M = 2.5
DOOR_HEIGHT_M = 2.05
MIN_ROOM_SIDE_M = 2.5
DOOR_WIDTH_RANGE_M = (0.9, 1.1)
DOOR_JAMB_M = 0.3
"""Least wall length left between a doorway and a crossing wall."""
_GRID_M = 0.05


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle ``[x0, x1] x [y0, y1]`` (metres)."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def width(self) -> float:
        return self.x1 - self.x0

    @property
    def depth(self) -> float:
        return self.y1 - self.y0

    @property
    def area(self) -> float:
        return self.width * self.depth

    def shrunk(self, margin: float) -> "Rect":
        """The rectangle with every side moved inwards by ``margin``."""
        return Rect(self.x0 + margin, self.y0 + margin, self.x1 - margin, self.y1 - margin)


@dataclass(frozen=True)
class WallLine:
    """A straight wall on the line ``x = at`` (``vertical``) or ``y = at``, spanning ``lo .. hi`` along it."""

    vertical: bool
    at: float
    lo: float
    hi: float
    openings: tuple[tuple[float, float], ...]
    """Doorways as (start, end) along the line, sorted."""


@dataclass(frozen=True)
class Room:
    """A room: its kind (``living``, ``kitchen``, ...) and its rectangle between wall centre lines."""

    kind: str
    rect: Rect

    @property
    def interior(self) -> Rect:
        """The floor inside the wall faces."""
        return self.rect.shrunk(WALL_THICKNESS_M / 2)


@dataclass(frozen=True)
class FloorPlan:
    """Rooms and walls of one apartment."""

    bounds: Rect
    rooms: tuple[Room, ...]
    walls: tuple[WallLine, ...]


def _snap(value: float) -> float:
    return round(value / _GRID_M) * _GRID_M


def _split(rects: list[Rect], rng: np.random.Generator) -> tuple[list[Rect], tuple[bool, float, float, float, int]]:
    """Split the largest splittable rectangle; returns the new list and (vertical, at, lo, hi, index)."""
    order = sorted(range(len(rects)), key=lambda i: -rects[i].area)
    for i in order:
        r = rects[i]
        vertical = r.width >= r.depth
        span = r.width if vertical else r.depth
        if span < 2 * MIN_ROOM_SIDE_M:
            vertical, span = not vertical, (r.depth if vertical else r.width)
            if span < 2 * MIN_ROOM_SIDE_M:
                continue
        start = r.x0 if vertical else r.y0
        low = max(MIN_ROOM_SIDE_M, 0.35 * span)
        at = _snap(start + rng.uniform(low, span - low))
        if vertical:
            parts = [Rect(r.x0, r.y0, at, r.y1), Rect(at, r.y0, r.x1, r.y1)]
            line = (True, at, r.y0, r.y1, i)
        else:
            parts = [Rect(r.x0, r.y0, r.x1, at), Rect(r.x0, at, r.x1, r.y1)]
            line = (False, at, r.x0, r.x1, i)
        return rects[:i] + parts + rects[i + 1:], line
    raise ValueError("no room is large enough to split")


def _door_on(line: tuple[bool, float, float, float], rects: list[Rect], rng: np.random.Generator):
    """A doorway (start, end) on the split line between two rooms that share enough of it, or None."""
    vertical, at, lo, hi = line
    width = _snap(rng.uniform(*DOOR_WIDTH_RANGE_M))
    below = [r for r in rects if abs((r.x1 if vertical else r.y1) - at) < 1e-6]
    above = [r for r in rects if abs((r.x0 if vertical else r.y0) - at) < 1e-6]
    choices = []
    for a in below:
        for b in above:
            a_lo, a_hi = (a.y0, a.y1) if vertical else (a.x0, a.x1)
            b_lo, b_hi = (b.y0, b.y1) if vertical else (b.x0, b.x1)
            start, end = max(a_lo, b_lo, lo) + DOOR_JAMB_M, min(a_hi, b_hi, hi) - DOOR_JAMB_M - width
            if end >= start:
                choices.append((start, end))
    if not choices:
        return None
    start, end = choices[int(rng.integers(len(choices)))]
    begin = _snap(rng.uniform(start, end))
    begin = min(max(begin, start), end)
    return (begin, begin + width)


def _kinds(count: int, rng: np.random.Generator) -> list[str]:
    """Room kinds from the largest room to the smallest."""
    middle = {3: ["bedroom"], 4: ["kitchen", "bedroom"], 5: ["kitchen", "bedroom", "study"],
              6: ["kitchen", "bedroom", "study", "bedroom"]}[count]
    rng.shuffle(middle)
    return ["living"] + middle + ["bathroom"]


def floor_plan(rng: np.random.Generator, rooms: int) -> FloorPlan:
    """Draw a floor plan with ``rooms`` rooms (3..6)."""
    if not 3 <= rooms <= 6:
        raise ValueError(f"rooms must be 3..6, not {rooms}")
    for _ in range(100):
        area = rooms * rng.uniform(11.0, 15.0)
        aspect = rng.uniform(1.0, 1.6)
        width, depth = _snap(np.sqrt(area * aspect)), _snap(np.sqrt(area / aspect))
        rects, lines = [Rect(0.0, 0.0, width, depth)], []
        try:
            while len(rects) < rooms:
                rects, line = _split(rects, rng)
                lines.append(line[:4])
        except ValueError:
            continue
        doors = [_door_on(line, rects, rng) for line in lines]
        if any(d is None for d in doors):
            continue
        walls = [WallLine(False, 0.0, 0.0, width, ()), WallLine(False, depth, 0.0, width, ()),
                 WallLine(True, 0.0, 0.0, depth, ()), WallLine(True, width, 0.0, depth, ())]
        walls += [WallLine(v, at, lo, hi, (door,)) for (v, at, lo, hi), door in zip(lines, doors)]
        ordered = sorted(rects, key=lambda r: (-r.area, r.x0, r.y0))
        plan_rooms = tuple(Room(kind, r) for kind, r in zip(_kinds(rooms, rng), ordered))
        return FloorPlan(Rect(0.0, 0.0, width, depth), plan_rooms, tuple(walls))
    raise RuntimeError("could not draw a floor plan; this is a bug in the generator")


def wall_boxes(wall: WallLine) -> list[tuple[np.ndarray, np.ndarray]]:
    """(centre (3,), half size (3,)) boxes of a wall: solid pieces between doorways and a lintel above each."""
    t = WALL_THICKNESS_M / 2
    pieces, start = [], wall.lo - t
    spans = []
    for a, b in wall.openings:
        spans.append((start, a, 0.0, WALL_HEIGHT_M))
        spans.append((a, b, DOOR_HEIGHT_M, WALL_HEIGHT_M))
        start = b
    spans.append((start, wall.hi + t, 0.0, WALL_HEIGHT_M))
    for a, b, z0, z1 in spans:
        if b - a <= 1e-6:
            continue
        along, half_along = (a + b) / 2, (b - a) / 2
        if wall.vertical:
            centre, half = (wall.at, along, (z0 + z1) / 2), (t, half_along, (z1 - z0) / 2)
        else:
            centre, half = (along, wall.at, (z0 + z1) / 2), (half_along, t, (z1 - z0) / 2)
        pieces.append((np.array(centre), np.array(half)))
    return pieces


def room_sides(plan: FloorPlan, room: Room,
               min_length_m: float = 0.0) -> list[tuple[str, float, list[tuple[float, float]]]]:
    """(side, wall face coordinate, solid intervals along it) for the north, south, east and west wall
    of ``room``: the stretches of wall face between doorways, each longer than ``min_length_m``."""
    r, inner = room.rect, room.interior
    sides = []
    for side, vertical, at, face, lo, hi in (("north", False, r.y1, inner.y1, inner.x0, inner.x1),
                                             ("south", False, r.y0, inner.y0, inner.x0, inner.x1),
                                             ("east", True, r.x1, inner.x1, inner.y0, inner.y1),
                                             ("west", True, r.x0, inner.x0, inner.y0, inner.y1)):
        gaps = sorted((a, b) for w in plan.walls if w.vertical == vertical and abs(w.at - at) < 1e-6
                      for a, b in w.openings if b > lo and a < hi)
        solid, start = [], lo
        for a, b in gaps:
            solid.append((start, a))
            start = b
        solid.append((start, hi))
        sides.append((side, face, [(a, b) for a, b in solid if b - a > min_length_m]))
    return sides
