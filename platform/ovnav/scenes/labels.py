"""The labelling convention that makes any MJCF scene a navigation scene.

A body named ``obj:<category>:<instance>`` is one object instance: every geom in its subtree belongs
to it. A geom may carry the same kind of name itself (for scenes without per-object bodies); a geom
label wins over a body label. ``<category>`` is a vocabulary key (``kitchen_counter``) or name,
``<instance>`` any token unique within the scene (``3``, ``by_window``)::

    <body name="obj:chair:0" pos="1 2 0"> <geom type="box" size=".2 .2 .45"/> </body>
    <geom name="obj:plant:balcony" type="cylinder" size=".15 .3" pos="3 1 .3"/>

``label_model`` turns a compiled model into per-geom instance and category ids, the lookup tables the
segmentation renderer and the task need.
"""

from dataclasses import dataclass

import mujoco
import numpy as np

from ovnav.errors import UserError
from ovnav.scenes.vocabulary import Category, by_key, category_id

OBJECT_PREFIX = "obj:"


def object_name(category: Category, instance: str | int) -> str:
    """The MJCF name that labels an object: ``obj:<category key>:<instance>``."""
    return f"{OBJECT_PREFIX}{category.key}:{instance}"


def parse_object_name(name: str) -> tuple[str, str] | None:
    """``(category text, instance)`` of a labelled name, or None when ``name`` is not a label."""
    if not name.startswith(OBJECT_PREFIX):
        return None
    parts = name[len(OBJECT_PREFIX):].split(":")
    if len(parts) != 2 or not all(parts):
        raise UserError(
            f"object name {name!r} does not follow 'obj:<category>:<instance>' "
            "(for example 'obj:chair:0'); fix the name attribute of that body or geom"
        )
    return parts[0], parts[1]


@dataclass(frozen=True)
class ObjectInstance:
    """One labelled object in a compiled model."""

    name: str
    """The MJCF name of the labelling body or geom."""
    category: Category
    instance_id: int
    """1-based index in ``SceneLabels.instances`` (0 is background in segmentation images)."""
    geom_ids: tuple[int, ...]
    """Every geom that belongs to the object."""


@dataclass(frozen=True)
class SceneLabels:
    """Per-geom lookup tables of a compiled model."""

    instances: tuple[ObjectInstance, ...]
    geom_instance: np.ndarray
    """(ngeom,) int32: instance id of each geom, 0 for unlabelled geoms."""
    geom_category: np.ndarray
    """(ngeom,) int32: category id of each geom, 0 for unlabelled geoms."""

    def of_category(self, category: Category) -> tuple[ObjectInstance, ...]:
        """All instances of ``category``."""
        return tuple(i for i in self.instances if i.category == category)


def _category_or_fail(text: str, where: str) -> Category:
    category = by_key(text)
    if category is None:
        raise UserError(
            f"{where}: unknown category {text!r}; use a vocabulary key such as 'chair' or "
            "'kitchen_counter' (list them with 'platform scenes list --categories')"
        )
    return category


def label_model(model: mujoco.MjModel, source: str = "model") -> SceneLabels:
    """Find every labelled body and geom of ``model`` and build the per-geom id tables.

    ``source`` names the scene file in error messages. Raises ``UserError`` for a malformed label,
    an unknown category or a label used twice.
    """
    body_label: dict[int, tuple[str, Category]] = {}
    for body_id in range(model.nbody):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body_id) or ""
        parsed = parse_object_name(name)
        if parsed is not None:
            body_label[body_id] = (name, _category_or_fail(parsed[0], f"{source}: body {name!r}"))

    owner: dict[str, tuple[Category, list[int]]] = {}
    for geom_id in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom_id) or ""
        parsed = parse_object_name(name)
        if parsed is not None:
            label = (name, _category_or_fail(parsed[0], f"{source}: geom {name!r}"))
        else:
            label = None
            body_id = int(model.geom_bodyid[geom_id])
            while body_id > 0:
                if body_id in body_label:
                    label = body_label[body_id]
                    break
                body_id = int(model.body_parentid[body_id])
        if label is not None:
            owner.setdefault(label[0], (label[1], []))[1].append(geom_id)

    for name, _ in body_label.values():
        if name not in owner:
            raise UserError(f"{source}: body {name!r} is labelled but has no geom; give it a visible geom")

    geom_instance = np.zeros(model.ngeom, np.int32)
    geom_category = np.zeros(model.ngeom, np.int32)
    instances = []
    for index, (name, (category, geom_ids)) in enumerate(owner.items(), start=1):
        instances.append(ObjectInstance(name, category, index, tuple(geom_ids)))
        geom_instance[geom_ids] = index
        geom_category[geom_ids] = category_id(category)
    return SceneLabels(tuple(instances), geom_instance, geom_category)
