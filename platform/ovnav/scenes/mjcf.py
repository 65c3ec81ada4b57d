"""Writing MJCF deterministically: fixed float formatting and labelled object bodies.

Numbers are written with at most 4 decimals (0.1 mm, 0.0001 deg), ``-0`` folded to ``0``, and
attributes in a fixed order, so the same scene always serialises to the same bytes.
"""

import xml.etree.ElementTree as ET

import numpy as np

from ovnav.scenes import meshes
from ovnav.scenes.labels import object_name
from ovnav.scenes.objects import ObjectModel

MESH_DIR = "assets"
"""Mesh files live in this folder next to the scene file."""


def num(value: float) -> str:
    """One number as MJCF text: up to 4 decimals, no trailing zeros, no ``-0``."""
    text = f"{float(value):.4f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def fmt(*values) -> str:
    """Space-separated numbers (scalars or sequences flattened)."""
    flat = np.concatenate([np.atleast_1d(np.asarray(v, float)) for v in values])
    return " ".join(num(v) for v in flat)


def sub(parent: ET.Element, tag: str, **attributes) -> ET.Element:
    """Append ``<tag .../>`` to ``parent``; ``None`` attributes are left out, others kept in order."""
    return ET.SubElement(parent, tag, {k: v for k, v in attributes.items() if v is not None})


class MeshAssets:
    """The ``<mesh>`` assets a scene needs: one per (unit mesh, scale), all sharing one file per shape."""

    def __init__(self) -> None:
        self._names: dict[tuple[str, str], str] = {}

    def asset_name(self, unit: str, scale: tuple[float, float, float]) -> str:
        """The asset name of unit mesh ``unit`` scaled to ``scale`` (registered on first use)."""
        key = (unit, fmt(scale))
        if key not in self._names:
            self._names[key] = f"{unit}_{sum(1 for u, _ in self._names if u == unit)}"
        return self._names[key]

    def units(self) -> list[str]:
        """Unit mesh names in use, sorted."""
        return sorted({unit for unit, _ in self._names})

    def write_assets(self, asset: ET.Element) -> None:
        """Append the ``<mesh>`` elements to the ``<asset>`` element."""
        for (unit, scale), name in self._names.items():
            sub(asset, "mesh", name=name, file=f"{MESH_DIR}/{unit}.stl", scale=scale)

    def files(self) -> dict[str, bytes]:
        """Relative path -> bytes of every mesh file in use."""
        return {f"{MESH_DIR}/{unit}.stl": meshes.stl_bytes(unit) for unit in self.units()}


def object_body(parent: ET.Element, model: ObjectModel, instance: str | int, pos_m, yaw_deg: float,
                assets: MeshAssets) -> ET.Element:
    """Append a static labelled body ``obj:<category>:<instance>`` holding the object's geoms."""
    body = sub(parent, "body", name=object_name(model.category, instance), pos=fmt(pos_m),
               euler=fmt(0, 0, yaw_deg) if num(yaw_deg) != "0" else None)
    for part in model.parts:
        euler = fmt(part.euler_deg) if any(num(a) != "0" for a in part.euler_deg) else None
        collide = None if part.collide else "0"
        rgba = fmt(part.rgba)
        if part.kind == "mesh":
            sub(body, "geom", type="mesh", mesh=assets.asset_name(part.mesh, part.size), pos=fmt(part.pos),
                euler=euler, rgba=rgba, contype=collide, conaffinity=collide)
        else:
            sub(body, "geom", type=part.kind, size=fmt(part.size), pos=fmt(part.pos), euler=euler, rgba=rgba,
                contype=collide, conaffinity=collide)
    return body


def to_bytes(root: ET.Element, comment: str | None = None) -> bytes:
    """The MJCF document as UTF-8 bytes, indented, with an optional leading comment."""
    ET.indent(root, space="  ")
    text = ET.tostring(root, encoding="unicode")
    if comment and "--" in comment:
        raise ValueError("an XML comment cannot contain '--'")
    header = f"<!-- {comment} -->\n" if comment else ""
    return (header + text + "\n").encode("utf-8")
