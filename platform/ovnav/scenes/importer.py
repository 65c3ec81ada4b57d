"""Turning a user's mesh (.glb, .gltf, .obj, .stl, .ply) into a labelled MJCF object.

The result is an include-able MJCF fragment ``<out>/<instance>.xml`` with one body
``obj:<category>:<instance>`` that holds the visual mesh (not colliding) and convex collision hulls,
plus the mesh files under ``<out>/assets/``. The object is moved so that the centre of the bottom of
its bounding box is the body origin (stand it on the floor with ``pos="x y 0"``). Collision hulls:
coacd's convex decomposition when that package is installed, otherwise the mesh is cut into
``hulls`` equal slabs along the axis that fits tightest and each slab gets its convex hull, which follows
tables, L-shapes and lamps far better than one hull. Mesh files are referenced relative to
``<out>``, so include the fragment from a scene file in that folder.
"""

from dataclasses import dataclass
from pathlib import Path
import xml.etree.ElementTree as ET

import numpy as np
import trimesh

from ovnav.atomic_io import write_bytes_atomic
from ovnav.errors import UserError
from ovnav.scenes.labels import object_name
from ovnav.scenes.mjcf import MESH_DIR, fmt, sub, to_bytes
from ovnav.scenes.vocabulary import Category

SUFFIXES = (".glb", ".gltf", ".obj", ".stl", ".ply", ".off")


@dataclass(frozen=True)
class ImportedObject:
    """What ``import_mesh`` wrote."""

    xml_path: Path
    mesh_files: tuple[Path, ...]
    body_name: str
    size_m: tuple[float, float, float]
    hulls: int


def load_mesh(path: Path, scale: float) -> trimesh.Trimesh:
    """The file's geometry as one mesh, scaled, with its bottom centre at the origin."""
    if path.suffix.lower() not in SUFFIXES:
        raise UserError(f"{path}: unsupported mesh type {path.suffix!r}; give one of {', '.join(SUFFIXES)}")
    if not path.is_file():
        raise UserError(f"{path}: no such file; give the path of a mesh file")
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as err:  # trimesh raises many types for broken files
        raise UserError(f"{path}: cannot read the mesh ({type(err).__name__}: {err}); re-export it from your "
                        "modelling tool as .glb, .obj or .stl") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise UserError(f"{path}: the file holds no triangles; export the object's geometry, not an empty scene")
    if not scale > 0:
        raise UserError(f"--scale must be positive, not {scale}")
    mesh = mesh.copy()
    mesh.apply_scale(scale)
    low, high = mesh.bounds
    mesh.apply_translation([-(low[0] + high[0]) / 2, -(low[1] + high[1]) / 2, -low[2]])
    return mesh


def slab_hulls(mesh: trimesh.Trimesh, count: int) -> list[trimesh.Trimesh]:
    """Convex hulls of ``count`` equal slabs of the mesh along x, y or z, whichever gives the least
    total hull volume (the tightest fit).

    The part of a closed surface between two planes is spanned by its vertices inside the slab and
    the crossings of its edges with the planes, so each hull contains that slab of the object.
    """
    options = [_slabs_along(mesh, count, axis) for axis in range(3)]
    return min(options, key=lambda hulls: sum(h.volume for h in hulls))


def _slabs_along(mesh: trimesh.Trimesh, count: int, axis: int) -> list[trimesh.Trimesh]:
    cuts = np.linspace(mesh.bounds[0][axis], mesh.bounds[1][axis], count + 1)
    vertices, edges = mesh.vertices, mesh.edges_unique
    hulls = []
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        along = vertices[:, axis]
        points = [vertices[(along >= lo - 1e-9) & (along <= hi + 1e-9)]]
        a, b = vertices[edges[:, 0]], vertices[edges[:, 1]]
        for plane in (lo, hi):
            da, db = a[:, axis] - plane, b[:, axis] - plane
            crossing = da * db < 0
            t = (da[crossing] / (da[crossing] - db[crossing]))[:, None]
            points.append(a[crossing] + t * (b[crossing] - a[crossing]))
        hull = _solid_hull(np.concatenate(points))
        if hull is not None:
            hulls.append(hull)
    return hulls or [_solid_hull(mesh.vertices)]


MIN_THICKNESS_M = 0.005
"""Flat parts (a poster, a sheet) get collision hulls at least this thick."""


def _solid_hull(cloud: np.ndarray) -> trimesh.Trimesh | None:
    """The convex hull of ``cloud`` (N, 3), thickened to ``MIN_THICKNESS_M`` where it is flat; None when
    the cloud is a single point."""
    if len(cloud) == 0 or np.ptp(cloud, axis=0).max() < 1e-6:
        return None
    centred = cloud - cloud.mean(axis=0)
    _, singular, axes = np.linalg.svd(centred, full_matrices=False)
    thin = axes[-1] * MIN_THICKNESS_M / 2
    if np.ptp(centred @ axes[-1]) < MIN_THICKNESS_M:
        cloud = np.concatenate([cloud + thin, cloud - thin])
        if singular[1] < 1e-9:  # a line: thicken sideways too
            side = axes[1] * MIN_THICKNESS_M / 2
            cloud = np.concatenate([cloud + side, cloud - side])
    with np.errstate(invalid="ignore", divide="ignore"):
        try:
            return trimesh.convex.convex_hull(cloud)
        except Exception:  # qhull rejects degenerate point sets
            return None


def collision_hulls(mesh: trimesh.Trimesh, count: int) -> list[trimesh.Trimesh]:
    """coacd's decomposition when installed, else ``slab_hulls``."""
    try:
        import coacd  # noqa: F401  (optional)
    except ImportError:
        return slab_hulls(mesh, count)
    parts = trimesh.decomposition.convex_decomposition(mesh, max_convex_hull=count)
    return [trimesh.Trimesh(p["vertices"], p["faces"]) for p in (parts if isinstance(parts, list) else [parts])]


def _colour(mesh: trimesh.Trimesh) -> tuple[float, float, float, float]:
    try:
        rgba = np.asarray(mesh.visual.main_color, float) / 255.0
    except Exception:  # texture visuals without a main colour
        return (0.7, 0.7, 0.7, 1.0)
    return (float(rgba[0]), float(rgba[1]), float(rgba[2]), 1.0)


def import_mesh(path: str | Path, category: Category, out_dir: str | Path, scale: float = 1.0,
                instance: str | None = None, hulls: int = 4, pos_xy_yaw=(0.0, 0.0, 0.0)) -> ImportedObject:
    """Convert the mesh file ``path`` into ``<out_dir>/<instance>.xml`` plus mesh files."""
    path, out_dir = Path(path), Path(out_dir)
    instance = instance or "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in path.stem)
    mesh = load_mesh(path, scale)
    pieces = collision_hulls(mesh, max(1, int(hulls)))
    stem = f"{category.key}_{instance}"
    files = {f"{MESH_DIR}/{stem}_visual.stl": mesh.export(file_type="stl")}
    for k, hull in enumerate(pieces):
        files[f"{MESH_DIR}/{stem}_hull_{k}.stl"] = hull.export(file_type="stl")

    root = ET.Element("mujoco", {"model": stem})
    asset = sub(root, "asset")
    for relative in files:
        # the visual mesh may be open or flat; its inertia never matters (it does not collide)
        shell = "shell" if relative.endswith("_visual.stl") else None
        sub(asset, "mesh", name=Path(relative).stem, file=relative, inertia=shell)
    world = sub(root, "worldbody")
    x, y, yaw = pos_xy_yaw
    body = sub(world, "body", name=object_name(category, instance), pos=fmt(x, y, 0),
               euler=fmt(0, 0, yaw) if yaw else None)
    sub(body, "geom", type="mesh", mesh=f"{stem}_visual", rgba=fmt(_colour(mesh)), contype="0", conaffinity="0",
        group="1")
    for k in range(len(pieces)):
        sub(body, "geom", type="mesh", mesh=f"{stem}_hull_{k}", rgba="0.5 0.5 0.5 0.3", group="3")
    comment = (f"imported from {path.name} by 'platform scenes import' as category {category.name!r}; "
               f"include it from a scene in this folder with an include element (file {stem}.xml)")
    xml_path = out_dir / f"{stem}.xml"
    for relative, data in files.items():
        write_bytes_atomic(out_dir / relative, data)
    write_bytes_atomic(xml_path, to_bytes(root, comment.replace("--", "-")))
    size = mesh.bounds[1] - mesh.bounds[0]
    return ImportedObject(xml_path, tuple(out_dir / r for r in files), object_name(category, instance),
                          (float(size[0]), float(size[1]), float(size[2])), len(pieces))
