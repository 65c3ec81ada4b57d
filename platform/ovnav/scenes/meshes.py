"""Unit meshes generated with trimesh for the object library (vases, lamp shades, foliage, ...).

Each mesh exactly fills the unit box ``[-0.5, 0.5] x [-0.5, 0.5] x [0, 1]`` (origin at the centre of
its base), so an instance's MJCF ``<mesh scale="width depth height">`` is its size in metres and one
file serves many instances. Shapes are fixed (noise uses a fixed seed), so the files are byte-identical on every run.
MuJoCo collides a mesh as its convex hull, which is the collision shape of every mesh geom here.
"""

from functools import lru_cache

import numpy as np
import trimesh

_SECTIONS = 24


def _revolve(profile_rz: list[tuple[float, float]]) -> trimesh.Trimesh:
    """Solid of revolution about z of the (radius, height) polyline, closed at both ends."""
    return trimesh.creation.revolve(np.array(profile_rz, float), sections=_SECTIONS)


def _noisy_sphere(seed: int, roughness: float, subdivisions: int = 2) -> trimesh.Trimesh:
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=0.5)
    rng = np.random.default_rng(seed)
    radial = 1.0 + roughness * (rng.random(len(sphere.vertices)) - 0.5)
    vertices = sphere.vertices * radial[:, None]
    vertices[:, 2] += 0.5
    return trimesh.Trimesh(vertices, sphere.faces, process=False)


def _star_extrusion(outline_xy: np.ndarray, thickness: float) -> trimesh.Trimesh:
    """Extrude a polygon that is star-shaped about the origin (fan triangulation), along +z from 0."""
    count = len(outline_xy)
    vertices_2d = np.concatenate([[[0.0, 0.0]], outline_xy])
    faces = np.array([[0, 1 + k, 1 + (k + 1) % count] for k in range(count)])
    return trimesh.creation.extrude_triangulation(vertices_2d, faces, thickness)


def _guitar_outline() -> np.ndarray:
    """Outline (N, 2) of a guitar body, 1 m long along y: a wide lower bout, a waist, a narrower top."""
    y = 0.5 * np.sin(np.linspace(-np.pi / 2, np.pi / 2, 25))
    envelope = np.sqrt(np.clip(1.0 - (2.0 * y) ** 2, 0.0, None)) ** 0.5
    half_width = 0.38 * envelope * (1.0 - 0.22 * np.exp(-((y - 0.05) / 0.12) ** 2)) * (1.0 - 0.25 * (y + 0.5))
    right = np.stack([half_width, y], axis=1)
    left = np.stack([-half_width[-2:0:-1], y[-2:0:-1]], axis=1)
    return np.concatenate([right, left])


def _fan_blades() -> trimesh.Trimesh:
    angles = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    radius = 0.12 + 0.38 * np.abs(np.sin(1.5 * angles)) ** 0.6
    outline = np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=1)
    return _star_extrusion(outline, 0.04)


def _builders() -> dict:
    return {
        "vase_round": lambda: _revolve([(0, 0), (0.25, 0), (0.48, 0.35), (0.35, 0.7), (0.16, 0.88),
                                        (0.22, 1.0), (0, 1.0)]),
        "vase_tall": lambda: _revolve([(0, 0), (0.35, 0), (0.5, 0.25), (0.42, 0.6), (0.3, 0.9),
                                       (0.34, 1.0), (0, 1.0)]),
        "lampshade": lambda: _revolve([(0, 0), (0.5, 0), (0.32, 1.0), (0, 1.0)]),
        "toilet_bowl": lambda: _revolve([(0, 0), (0.3, 0), (0.36, 0.45), (0.5, 0.85), (0.5, 1.0), (0, 1.0)]),
        "bucket": lambda: _revolve([(0, 0), (0.38, 0), (0.5, 1.0), (0, 1.0)]),
        "basket": lambda: _revolve([(0, 0), (0.36, 0), (0.48, 0.4), (0.5, 1.0), (0, 1.0)]),
        "kettle": lambda: _revolve([(0, 0), (0.5, 0), (0.5, 0.15), (0.42, 0.7), (0.22, 0.95),
                                    (0.12, 1.0), (0, 1.0)]),
        "pot": lambda: _revolve([(0, 0), (0.36, 0), (0.5, 0.9), (0.5, 1.0), (0, 1.0)]),
        "foliage": lambda: _noisy_sphere(seed=7, roughness=0.45),
        "clothes_pile": lambda: _noisy_sphere(seed=11, roughness=0.35, subdivisions=1),
        "globe": lambda: _noisy_sphere(seed=0, roughness=0.0),
        "guitar_body": lambda: _star_extrusion(_guitar_outline(), 1.0),
        "fan_blades": _fan_blades,
        "rounded_box": lambda: trimesh.creation.capsule(height=0.5, radius=0.25, count=[12, 6]),
    }


MESH_NAMES: tuple[str, ...] = tuple(_builders())


@lru_cache(maxsize=None)
def unit_mesh(name: str) -> trimesh.Trimesh:
    """The unit mesh ``name`` (one of ``MESH_NAMES``), fitted to the unit box."""
    mesh = _builders()[name]()
    low, high = mesh.bounds
    vertices = (mesh.vertices - [(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]]) / (high - low)
    return trimesh.Trimesh(vertices, mesh.faces, process=False)


@lru_cache(maxsize=None)
def stl_bytes(name: str) -> bytes:
    """Binary STL of the unit mesh ``name`` (deterministic)."""
    return unit_mesh(name).export(file_type="stl")
