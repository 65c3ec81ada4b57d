"""Placing object instances in a room without interpenetration.

Every placed object keeps its footprint as an oriented rectangle (the xy bounding box of its parts,
rotated by its yaw) and its height interval; two objects conflict when their rectangles, grown by
a clearance, overlap (separating-axis test) and their height intervals overlap. Objects against a
wall touch the wall face with their back (+y in the object frame) and stay clear of doorways;
free-standing ones keep ``PASSAGE_M`` from walls and from each other so that the robot can pass;
SURFACE objects stand inside the top rectangle of a supporting object.
"""

from dataclasses import dataclass

import numpy as np

from ovnav.scenes.layout import FloorPlan, Rect, Room, room_sides
from ovnav.scenes.objects import FLAT, FLOOR, HUNG, SURFACE, WALL, ObjectModel

PASSAGE_M = 0.5
"""Clearance around free-standing objects: a 0.34 m robot plus a grid cell on each side."""
TOUCH_M = 0.02
"""Clearance between objects that may stand close (a chair at a table, a nightstand by a bed)."""
DOOR_DEPTH_M = 1.0
"""Depth of the keep-clear zone in front of a doorway."""
SURFACE_GAP_M = 0.002
"""Gap between a supporting top and the object on it."""
_TRIES = 60
HARD_TOPS = ("table", "desk", "cabinet", "dresser", "nightstand", "kitchen_counter")
SOFT_TOPS = ("sofa", "bed", "bench")
SUPPORTS: dict[str, tuple[str, ...]] = {
    "pillow": SOFT_TOPS, "teddy_bear": SOFT_TOPS,
    "laptop": ("desk", "table", "bed"),
    "microwave": ("kitchen_counter",), "kettle": ("kitchen_counter", "table"),
    "tv": ("cabinet", "dresser", "desk"),
}
"""Which tops each SURFACE category may stand on (others: any of ``HARD_TOPS``)."""


@dataclass(frozen=True)
class Placed:
    """One object at its pose."""

    model: ObjectModel
    pos_m: tuple[float, float, float]
    """Body origin in the world."""
    yaw_deg: float
    room: int
    support: int | None = None
    """Index of the object this one stands on."""

    def rect(self, grow_m: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(centre (2,), half size (2,), axes (2, 2)) of the footprint grown by ``grow_m``."""
        (x0, y0, _), (x1, y1, _) = self.model.bounds
        yaw = np.radians(self.yaw_deg)
        axes = np.array([[np.cos(yaw), np.sin(yaw)], [-np.sin(yaw), np.cos(yaw)]])
        local_centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
        centre = np.asarray(self.pos_m[:2]) + local_centre @ axes
        return centre, np.array([(x1 - x0) / 2 + grow_m, (y1 - y0) / 2 + grow_m]), axes

    @property
    def z_range(self) -> tuple[float, float]:
        return self.pos_m[2] + float(self.model.bounds[0][2]), self.pos_m[2] + float(self.model.bounds[1][2])

    def corners(self) -> np.ndarray:
        """(4, 2) world corners of the footprint."""
        centre, half, axes = self.rect()
        signs = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
        return centre + (signs * half) @ axes


def rects_overlap(a, b) -> bool:
    """Whether two oriented rectangles ``(centre, half, axes)`` overlap (touching does not count)."""
    (ca, ha, aa), (cb, hb, ab) = a, b
    d = cb - ca
    for axis in (*aa, *ab):
        reach_a = np.sum(ha * np.abs(aa @ axis))
        reach_b = np.sum(hb * np.abs(ab @ axis))
        if abs(d @ axis) >= reach_a + reach_b - 1e-9:
            return False
    return True


class RoomPlacer:
    """Places objects in one room of a floor plan, tracking everything placed in the apartment."""

    def __init__(self, plan: FloorPlan, room_index: int, placed: list[Placed], rng: np.random.Generator):
        self.room_index = room_index
        self.room: Room = plan.rooms[room_index]
        self.inner: Rect = self.room.interior
        self.placed = placed
        self.rng = rng
        self.sides = self._sides(plan)
        self.door_zones = self._door_zones(plan)

    def _sides(self, plan: FloorPlan) -> list[tuple[str, float, list[tuple[float, float]]]]:
        """(side, face coordinate, solid intervals of at least 0.3 m) for the four walls of the room."""
        return room_sides(plan, self.room, min_length_m=0.3)

    def _door_zones(self, plan: FloorPlan) -> list[tuple]:
        """Keep-clear rectangles in front of the room's doorways."""
        zones = []
        r = self.room.rect
        for w in plan.walls:
            for a, b in w.openings:
                lo, hi = (r.y0, r.y1) if w.vertical else (r.x0, r.x1)
                low_edge, high_edge = (r.x0, r.x1) if w.vertical else (r.y0, r.y1)
                on_edge = abs(w.at - low_edge) < 1e-6 or abs(w.at - high_edge) < 1e-6
                if not on_edge or b <= lo or a >= hi:
                    continue
                along = ((a + b) / 2, (b - a) / 2 + 0.2)
                centre = np.array([w.at, along[0]] if w.vertical else [along[0], w.at])
                half = np.array([DOOR_DEPTH_M, along[1]] if w.vertical else [along[1], DOOR_DEPTH_M])
                zones.append((centre, half, np.eye(2)))
        return zones

    def _inside(self, candidate: Placed, margin_m: float) -> bool:
        corners = candidate.corners()
        box = self.inner.shrunk(margin_m)
        return bool(np.all(corners[:, 0] >= box.x0 - 1e-6) and np.all(corners[:, 0] <= box.x1 + 1e-6)
                    and np.all(corners[:, 1] >= box.y0 - 1e-6) and np.all(corners[:, 1] <= box.y1 + 1e-6))

    def _clear(self, candidate: Placed, grow_m: float, ignore: tuple[int, ...] = ()) -> bool:
        z0, z1 = candidate.z_range
        mine = candidate.rect(grow_m)
        if candidate.model.placement != HUNG and candidate.support is None:
            if any(rects_overlap(mine, zone) for zone in self.door_zones):
                return False
        for index, other in enumerate(self.placed):
            if index in ignore or other.model.placement == FLAT:
                continue
            oz0, oz1 = other.z_range
            if oz0 >= z1 or z0 >= oz1:
                continue
            if rects_overlap(mine, other.rect()):
                return False
        return True

    def _accept(self, candidate: Placed) -> int:
        self.placed.append(candidate)
        return len(self.placed) - 1

    def against_wall(self, model: ObjectModel, near: int | None = None, grow_m: float = TOUCH_M) -> int | None:
        """Put ``model`` with its back on a wall face; ``near`` (an index) is tried as a neighbour first."""
        (x0, y0, _), (x1, y1, _) = model.bounds
        half_w = (x1 - x0) / 2
        for attempt in range(_TRIES):
            side, face, solid = self.sides[int(self.rng.integers(4))]
            if near is not None and attempt < _TRIES // 2:
                side, face, solid, wanted = self._beside(near, half_w)
                if side is None:
                    continue
            else:
                fitting = [(a, b) for a, b in solid if b - a >= 2 * half_w + 0.04]
                if not fitting:
                    continue
                a, b = fitting[int(self.rng.integers(len(fitting)))]
                wanted = self.rng.uniform(a + half_w + 0.02, b - half_w - 0.02)
            candidate = self._on_side(model, side, face, wanted)
            if self._inside(candidate, 0.0) and self._clear(candidate, grow_m):
                return self._accept(candidate)
        return None

    def _beside(self, index: int, half_w: float):
        """A side and an along-wall centre right next to the wall object ``index``."""
        other = self.placed[index]
        yaw = round(other.yaw_deg) % 360
        side = {0: "north", 180: "south", 270: "east", 90: "west"}.get(yaw)
        if side is None:
            return None, None, None, None
        _, face, solid = next(s for s in self.sides if s[0] == side)
        centre, half, _ = other.rect()
        along_centre, along_half = (centre[0], half[0]) if side in ("north", "south") else (centre[1], half[0])
        sign = 1 if self.rng.random() < 0.5 else -1
        return side, face, solid, along_centre + sign * (along_half + half_w + 0.03)

    def _on_side(self, model: ObjectModel, side: str, face: float, along: float) -> Placed:
        (x0, y0, _), (x1, y1, _) = model.bounds
        centre_x = (x0 + x1) / 2
        back = y1 + 0.001
        yaw = {"north": 0.0, "south": 180.0, "east": 270.0, "west": 90.0}[side]
        if side == "north":
            pos = (along - centre_x, face - back)
        elif side == "south":
            pos = (along + centre_x, face + back)
        elif side == "east":
            pos = (face - back, along + centre_x)
        else:
            pos = (face + back, along - centre_x)
        return Placed(model, (float(pos[0]), float(pos[1]), 0.0), yaw, self.room_index)

    def free_standing(self, model: ObjectModel, grow_m: float = PASSAGE_M) -> int | None:
        """Put ``model`` clear of walls and other objects by ``grow_m``."""
        size = model.size_m
        for _ in range(_TRIES):
            if self.inner.width < size[0] + 2 * grow_m or self.inner.depth < size[1] + 2 * grow_m:
                break
            x = self.rng.uniform(self.inner.x0, self.inner.x1)
            y = self.rng.uniform(self.inner.y0, self.inner.y1)
            yaw = float(self.rng.integers(0, 24)) * 15.0
            candidate = Placed(model, (float(x), float(y), 0.0), yaw, self.room_index)
            if self._inside(candidate, grow_m) and self._clear(candidate, grow_m):
                return self._accept(candidate)
        return None

    def facing(self, model: ObjectModel, target: int, side: int) -> int | None:
        """Put a seat on side ``side`` (0..3) of the object ``target``, its front towards it."""
        other = self.placed[target]
        centre, half, axes = other.rect()
        depth = model.size_m[1]
        direction = axes[side % 2] * (1 if side < 2 else -1)
        distance = half[side % 2] + depth / 2 + 0.06
        (x0, y0, _), (x1, y1, _) = model.bounds
        yaw = float(np.degrees(np.arctan2(direction[1], direction[0]))) - 90.0
        seat = centre + direction * distance
        rotation = np.array([[np.cos(np.radians(yaw)), -np.sin(np.radians(yaw))],
                             [np.sin(np.radians(yaw)), np.cos(np.radians(yaw))]])
        origin = seat - rotation @ np.array([(x0 + x1) / 2, (y0 + y1) / 2])
        candidate = Placed(model, (float(origin[0]), float(origin[1]), 0.0), yaw % 360.0, self.room_index)
        if self._inside(candidate, 0.05) and self._clear(candidate, TOUCH_M):
            return self._accept(candidate)
        return None

    def on_surface(self, model: ObjectModel) -> int | None:
        """Put ``model`` on the top of an object in this room."""
        allowed = SUPPORTS.get(model.category.key, HARD_TOPS)
        supports = [i for i, p in enumerate(self.placed) if p.room == self.room_index
                    and p.model.top_rect is not None and p.support is None and p.model.category.key in allowed]
        if not supports:
            return None
        (x0, y0, z0), (x1, y1, _) = model.bounds
        for _ in range(_TRIES // 2):
            index = supports[int(self.rng.integers(len(supports)))]
            support = self.placed[index]
            sx0, sx1, sy0, sy1 = support.model.top_rect
            flip = 180.0 if self.rng.random() < 0.3 else 0.0
            if sx1 - sx0 < (x1 - x0) + 0.04 or sy1 - sy0 < (y1 - y0) + 0.04:
                continue
            cx = self.rng.uniform(sx0 + 0.02 + (x1 - x0) / 2, sx1 - 0.02 - (x1 - x0) / 2)
            cy = self.rng.uniform(sy0 + 0.02 + (y1 - y0) / 2, sy1 - 0.02 - (y1 - y0) / 2)
            yaw = support.yaw_deg + flip
            local_origin = np.array([cx, cy]) - (np.array([(x0 + x1) / 2, (y0 + y1) / 2])
                                                  * (-1 if flip else 1))
            r = np.radians(support.yaw_deg)
            rotation = np.array([[np.cos(r), -np.sin(r)], [np.sin(r), np.cos(r)]])
            xy = np.asarray(support.pos_m[:2]) + rotation @ local_origin
            z = support.pos_m[2] + support.model.surface_z_m + SURFACE_GAP_M - z0
            candidate = Placed(model, (float(xy[0]), float(xy[1]), float(z)), yaw % 360.0, self.room_index, index)
            if self._clear(candidate, 0.01, ignore=(index,)):
                return self._accept(candidate)
        return None

    def flat(self, model: ObjectModel) -> int | None:
        """Lay a rug near the middle of the room (others may stand on it)."""
        size = model.size_m
        if self.inner.width < size[0] + 0.6 or self.inner.depth < size[1] + 0.6:
            return None
        x = (self.inner.x0 + self.inner.x1) / 2 + self.rng.uniform(-0.3, 0.3)
        y = (self.inner.y0 + self.inner.y1) / 2 + self.rng.uniform(-0.3, 0.3)
        return self._accept(Placed(model, (float(x), float(y), 0.0), 0.0, self.room_index))

    def place(self, model: ObjectModel, near: int | None = None) -> int | None:
        """Place ``model`` by its placement kind; None when there is no room for it."""
        if model.placement in (WALL, HUNG):
            return self.against_wall(model, near=near)
        if model.placement == FLOOR:
            found = self.free_standing(model)
            return found if found is not None else self.against_wall(model, grow_m=TOUCH_M)
        if model.placement == SURFACE:
            return self.on_surface(model)
        if model.placement == FLAT:
            return self.flat(model)
        raise ValueError(f"unknown placement {model.placement!r}")
