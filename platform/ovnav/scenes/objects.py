"""The object library: every vocabulary category as a parametric model made of MuJoCo geoms.

An ``ObjectModel`` is a list of ``Part`` s (one geom each) in the object frame: origin on the floor
at the centre of the footprint, +z up, the object's back towards +y (the side that goes against a
wall), its front towards -y. ``build(category, rng)`` draws one instance: a shape variant, a size and
colours. The builders live in ``ovnav.scenes.furniture`` (large pieces) and ``ovnav.scenes.items``
(things that stand on the floor, on a surface or hang on a wall); sizes are realistic and nothing is
smaller than about 0.25 m, so a camera at 1.31 m sees every object.
"""

from dataclasses import dataclass, field

import numpy as np

from ovnav.scenes.vocabulary import VOCABULARY, Category, by_key

WALL = "wall"
"""Stands on the floor with its back against a wall."""
FLOOR = "floor"
"""Stands anywhere on the floor, clear of walls."""
SURFACE = "surface"
"""Stands on the top of another object (a table, a counter, a nightstand, a bed or sofa seat)."""
HUNG = "hung"
"""Hangs on a wall; its parts are built at their height above the floor."""
FLAT = "flat"
"""Lies flat on the floor (a rug): others may stand on it, and it does not collide."""
PLACEMENTS = (WALL, FLOOR, SURFACE, HUNG, FLAT)


@dataclass(frozen=True)
class Part:
    """One geom of an object, in the object frame (metres, degrees)."""

    kind: str
    """``box``, ``cylinder``, ``sphere``, ``capsule``, ``ellipsoid`` or ``mesh``."""
    size: tuple[float, ...]
    """MuJoCo ``size`` (half sizes, radius and half length); for ``mesh`` the full (width, depth,
    height) the unit mesh is scaled to."""
    pos: tuple[float, float, float]
    """Geom centre; for ``mesh`` the centre of the mesh's base."""
    rgba: tuple[float, float, float, float]
    euler_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Rotation about x, y, z (MJCF ``euler``, degrees)."""
    mesh: str | None = None
    """Unit mesh name (``ovnav.scenes.meshes.MESH_NAMES``) for ``kind == "mesh"``."""
    collide: bool = True
    """False for decoration that the robot passes through (handles, rugs)."""

    def local_corners(self) -> np.ndarray:
        """(8, 3) corners of the part's bounding box in its own geom frame."""
        if self.kind == "mesh":
            w, d, h = self.size
            low, high = np.array([-w / 2, -d / 2, 0.0]), np.array([w / 2, d / 2, h])
        else:
            s = tuple(self.size) + (0.0,) * (3 - len(self.size))
            half = {"box": s, "ellipsoid": s, "sphere": (s[0],) * 3,
                    "cylinder": (s[0], s[0], s[1]), "capsule": (s[0], s[0], s[1] + s[0])}[self.kind]
            low, high = -np.asarray(half, float), np.asarray(half, float)
        return np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1])
                         for z in (low[2], high[2])])

    def corners(self) -> np.ndarray:
        """(8, 3) corners of the part's bounding box in the object frame."""
        return self.local_corners() @ rotation_xyz(self.euler_deg).T + np.asarray(self.pos, float)


def rotation_xyz(euler_deg: tuple[float, float, float]) -> np.ndarray:
    """3x3 rotation of MJCF ``euler`` with the default ``eulerseq="xyz"`` (intrinsic x, then y, then z)."""
    ax, ay, az = np.radians(euler_deg)
    rx = np.array([[1, 0, 0], [0, np.cos(ax), -np.sin(ax)], [0, np.sin(ax), np.cos(ax)]])
    ry = np.array([[np.cos(ay), 0, np.sin(ay)], [0, 1, 0], [-np.sin(ay), 0, np.cos(ay)]])
    rz = np.array([[np.cos(az), -np.sin(az), 0], [np.sin(az), np.cos(az), 0], [0, 0, 1]])
    return rx @ ry @ rz


@dataclass(frozen=True)
class ObjectModel:
    """One drawn instance of a category, ready to be placed."""

    category: Category
    parts: tuple[Part, ...]
    placement: str
    """One of ``PLACEMENTS``."""
    surface_z_m: float | None = None
    """Height of a top that SURFACE objects may stand on, or None."""
    surface_rect: tuple[float, float, float, float] | None = None
    """(x0, x1, y0, y1) of that top in the object frame (default: the whole bounding box)."""
    bounds: np.ndarray = field(init=False, compare=False)
    """(2, 3) min and max corner of all parts in the object frame."""

    def __post_init__(self) -> None:
        corners = np.concatenate([p.corners() for p in self.parts])
        object.__setattr__(self, "bounds", np.stack([corners.min(axis=0), corners.max(axis=0)]))

    @property
    def top_rect(self) -> tuple[float, float, float, float] | None:
        """(x0, x1, y0, y1) of the top SURFACE objects may stand on, or None when there is none."""
        if self.surface_z_m is None:
            return None
        if self.surface_rect is not None:
            return self.surface_rect
        (x0, y0, _), (x1, y1, _) = self.bounds
        return (float(x0), float(x1), float(y0), float(y1))

    @property
    def size_m(self) -> np.ndarray:
        """(3,) width (x), depth (y) and height (z) of the bounding box."""
        return self.bounds[1] - self.bounds[0]


def box(half: tuple[float, float, float], pos: tuple[float, float, float], rgba, collide: bool = True,
        euler_deg=(0.0, 0.0, 0.0)) -> Part:
    """A box part from half sizes."""
    return Part("box", tuple(half), tuple(pos), tuple(rgba), tuple(euler_deg), collide=collide)


def slab(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float, rgba, collide: bool = True) -> Part:
    """An axis-aligned box part spanning ``[x0, x1] x [y0, y1] x [z0, z1]``."""
    return box(((x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2), ((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2),
               rgba, collide)


def cylinder(radius: float, z0: float, z1: float, rgba, xy=(0.0, 0.0), collide: bool = True) -> Part:
    """An upright cylinder part spanning heights ``z0 .. z1``."""
    return Part("cylinder", (radius, (z1 - z0) / 2), (xy[0], xy[1], (z0 + z1) / 2), tuple(rgba), collide=collide)


def mesh(name: str, width: float, depth: float, height: float, rgba, pos=(0.0, 0.0, 0.0),
         euler_deg=(0.0, 0.0, 0.0)) -> Part:
    """A unit mesh scaled to width x depth x height, its base centre at ``pos``."""
    return Part("mesh", (width, depth, height), tuple(pos), tuple(rgba), tuple(euler_deg), mesh=name)


def legs(half_x: float, half_y: float, height: float, thickness: float, rgba) -> list[Part]:
    """Four square legs at the corners of a ``2*half_x`` by ``2*half_y`` rectangle."""
    t = thickness / 2
    return [box((t, t, height / 2), (sx * (half_x - t), sy * (half_y - t), height / 2), rgba)
            for sx in (-1, 1) for sy in (-1, 1)]


def shade(rgb, rng: np.random.Generator, spread: float = 0.06) -> tuple[float, float, float, float]:
    """``rgb`` with a little random variation, as an opaque rgba."""
    varied = np.clip(np.asarray(rgb, float) + rng.uniform(-spread, spread, 3), 0.02, 0.98)
    return (float(varied[0]), float(varied[1]), float(varied[2]), 1.0)


def pick(rng: np.random.Generator, options):
    """One element of ``options`` drawn by ``rng``."""
    return options[int(rng.integers(len(options)))]


WOODS = ((0.55, 0.36, 0.20), (0.72, 0.55, 0.36), (0.35, 0.22, 0.12), (0.85, 0.75, 0.60), (0.25, 0.18, 0.14))
FABRICS = ((0.20, 0.32, 0.55), (0.55, 0.20, 0.20), (0.35, 0.45, 0.30), (0.60, 0.58, 0.52), (0.30, 0.30, 0.33),
           (0.75, 0.60, 0.35), (0.45, 0.30, 0.50))
WHITES = ((0.93, 0.93, 0.92), (0.85, 0.86, 0.88), (0.97, 0.95, 0.90))
METALS = ((0.75, 0.76, 0.78), (0.45, 0.46, 0.48), (0.20, 0.20, 0.22))
BRIGHTS = ((0.85, 0.20, 0.15), (0.15, 0.45, 0.80), (0.95, 0.75, 0.10), (0.20, 0.65, 0.35), (0.90, 0.45, 0.10),
           (0.60, 0.25, 0.65))
DARK = (0.06, 0.06, 0.07, 1.0)


def builders() -> dict:
    """Category key -> builder ``(rng) -> ObjectModel`` for every category of the library."""
    from ovnav.scenes import furniture, items

    return {**furniture.BUILDERS, **items.BUILDERS}


def build(category: Category | str, rng: np.random.Generator) -> ObjectModel:
    """Draw one instance of ``category`` (a Category or its key)."""
    if isinstance(category, str):
        found = by_key(category)
        if found is None:
            raise KeyError(f"unknown category {category!r}")
        category = found
    return builders()[category.key](rng)


def constructible_categories() -> tuple[Category, ...]:
    """Vocabulary categories the library can build."""
    table = builders()
    return tuple(c for c in VOCABULARY if c.key in table)
