"""Object-goal episodes and their versioned file format (JSON, gzipped when the name ends in ``.gz``).

An episode is a start pose in a scene plus a goal: a text, the vocabulary category it names, and the
goal set (every instance of that category in the scene and their viewpoints). Many episodes share
one goal set, so a file stores each goal set once (as HM3D-OVON stores goals by category)::

    {
      "format": "ovnav-objectnav-episodes",
      "version": 1,
      "split": "val_unseen",                       # train | val_seen | val_seen_synonyms | val_unseen
      "info": {...},                               # how the file was made (generator settings)
      "goal_sets": {
        "apartment_03/vase": {
          "scene": "apartment_03",                 # a shipped scene name or a path
          "category": "vase",                      # vocabulary name
          "instances": {"obj:vase:0": [[x, y], ...], ...}   # viewpoints in metres, world frame
        }
      },
      "episodes": [
        {"episode_id": "val_unseen-000000", "goal_set": "apartment_03/vase", "goal_text": "vase",
         "start_xy_m": [x, y], "start_yaw_rad": yaw, "geodesic_distance_m": d}
      ]
    }

A viewpoint is a navigable position within about 1 m of the instance's surface from which a camera
at the episode's height sees it. ``geodesic_distance_m`` is the shortest navigable path from the
start to the nearest viewpoint of any instance.
"""

import gzip
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ovnav.atomic_io import write_bytes_atomic
from ovnav.errors import UserError
from ovnav.scenes import vocabulary

FORMAT_NAME = "ovnav-objectnav-episodes"
FORMAT_VERSION = 1
SPLITS: tuple[str, ...] = ("train", "val_seen", "val_seen_synonyms", "val_unseen")


@dataclass(frozen=True)
class GoalSet:
    """Every instance of one category in one scene, with its viewpoints."""

    scene: str
    category: str
    """Vocabulary name of the goal category."""
    instances: tuple[str, ...]
    """MJCF names of the goal instances (``obj:<key>:<instance>``)."""
    viewpoints_xy_m: tuple[np.ndarray, ...]
    """Per instance, an (N_i, 2) float array of viewpoint positions (world x, y in metres)."""

    @property
    def key(self) -> str:
        return f"{self.scene}/{self.category}"

    def all_viewpoints_xy_m(self) -> np.ndarray:
        """(N, 2) float64: the viewpoints of every instance stacked."""
        return np.concatenate([np.asarray(v, np.float64).reshape(-1, 2) for v in self.viewpoints_xy_m])


@dataclass(frozen=True)
class Episode:
    """One navigation episode."""

    episode_id: str
    goal_set: GoalSet
    goal_text: str
    """What the agent is told (the category name, a synonym, or free text naming it)."""
    start_xy_m: tuple[float, float]
    start_yaw_rad: float
    geodesic_distance_m: float
    """Shortest navigable path length from the start to the nearest viewpoint."""
    split: str

    @property
    def scene(self) -> str:
        return self.goal_set.scene

    @property
    def goal_category(self) -> vocabulary.Category:
        category = vocabulary.by_key(self.goal_set.category)
        if category is None:
            raise UserError(f"episode {self.episode_id}: unknown goal category {self.goal_set.category!r}")
        return category

    @property
    def goal_instances(self) -> tuple[str, ...]:
        return self.goal_set.instances



def _round_xy(xy: np.ndarray) -> list[list[float]]:
    return [[round(float(x), 4), round(float(y), 4)] for x, y in np.asarray(xy).reshape(-1, 2)]


def to_dict(episodes: list[Episode], split: str, info: dict[str, Any] | None = None) -> dict[str, Any]:
    """The JSON document of ``episodes`` (all of split ``split``)."""
    if split not in SPLITS:
        raise UserError(f"unknown split {split!r}; choose one of: {', '.join(SPLITS)}")
    goal_sets: dict[str, dict[str, Any]] = {}
    records = []
    for ep in episodes:
        gs = ep.goal_set
        if gs.key not in goal_sets:
            goal_sets[gs.key] = {
                "scene": gs.scene,
                "category": gs.category,
                "instances": {name: _round_xy(v) for name, v in zip(gs.instances, gs.viewpoints_xy_m)},
            }
        records.append(
            {
                "episode_id": ep.episode_id,
                "goal_set": gs.key,
                "goal_text": ep.goal_text,
                "start_xy_m": [round(float(ep.start_xy_m[0]), 4), round(float(ep.start_xy_m[1]), 4)],
                "start_yaw_rad": round(float(ep.start_yaw_rad), 6),
                "geodesic_distance_m": round(float(ep.geodesic_distance_m), 4),
            }
        )
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "split": split,
        "info": dict(info or {}),
        "goal_sets": goal_sets,
        "episodes": records,
    }


def save(path: str | Path, episodes: list[Episode], split: str, info: dict[str, Any] | None = None) -> Path:
    """Write ``episodes`` to ``path`` (gzipped when it ends in ``.gz``) atomically; returns the path."""
    path = Path(path)
    text = json.dumps(to_dict(episodes, split, info), separators=(",", ":")).encode()
    write_bytes_atomic(path, gzip.compress(text, mtime=0) if path.suffix == ".gz" else text)
    return path


def _field(obj: dict[str, Any], name: str, kind: type | tuple[type, ...], where: str) -> Any:
    if name not in obj:
        raise UserError(f"{where}: missing field {name!r}; regenerate the file with 'platform episodes generate'")
    value = obj[name]
    if not isinstance(value, kind):
        raise UserError(f"{where}: field {name!r} has type {type(value).__name__}, expected {kind}")
    return value


def _xy(value: Any, where: str) -> np.ndarray:
    arr = np.asarray(value, np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) == 0:
        raise UserError(f"{where}: expected a non-empty list of [x, y] pairs, got shape {arr.shape}")
    return arr


def from_dict(doc: Any, source: str = "episodes") -> tuple[list[Episode], str, dict[str, Any]]:
    """Parse a JSON document into ``(episodes, split, info)``; ``UserError`` names what is wrong."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        raise UserError(f"{source}: not an ovnav episode file (field 'format' must be {FORMAT_NAME!r})")
    version = doc.get("version")
    if version != FORMAT_VERSION:
        raise UserError(
            f"{source}: episode format version {version!r} is not supported (this ovnav reads version "
            f"{FORMAT_VERSION}); regenerate the file with 'platform episodes generate'"
        )
    split = _field(doc, "split", str, source)
    if split not in SPLITS:
        raise UserError(f"{source}: unknown split {split!r}; choose one of: {', '.join(SPLITS)}")
    goal_sets: dict[str, GoalSet] = {}
    for key, gs in _field(doc, "goal_sets", dict, source).items():
        where = f"{source}: goal set {key!r}"
        category = _field(gs, "category", str, where)
        if vocabulary.by_key(category) is None:
            raise UserError(f"{where}: unknown category {category!r}; use a vocabulary name")
        instances = _field(gs, "instances", dict, where)
        if not instances:
            raise UserError(f"{where}: no instances")
        goal_sets[key] = GoalSet(
            scene=_field(gs, "scene", str, where),
            category=category,
            instances=tuple(instances),
            viewpoints_xy_m=tuple(_xy(v, f"{where} instance {n!r}") for n, v in instances.items()),
        )
    episodes = []
    for index, rec in enumerate(_field(doc, "episodes", list, source)):
        where = f"{source}: episode #{index}"
        key = _field(rec, "goal_set", str, where)
        if key not in goal_sets:
            raise UserError(f"{where}: goal set {key!r} is not in 'goal_sets'")
        start = _field(rec, "start_xy_m", list, where)
        if len(start) != 2:
            raise UserError(f"{where}: 'start_xy_m' must be [x, y]")
        episodes.append(
            Episode(
                episode_id=_field(rec, "episode_id", str, where),
                goal_set=goal_sets[key],
                goal_text=_field(rec, "goal_text", str, where),
                start_xy_m=(float(start[0]), float(start[1])),
                start_yaw_rad=float(_field(rec, "start_yaw_rad", (int, float), where)),
                geodesic_distance_m=float(_field(rec, "geodesic_distance_m", (int, float), where)),
                split=split,
            )
        )
    return episodes, split, dict(doc.get("info", {}))


def load_with_info(path: str | Path) -> tuple[list[Episode], str, dict[str, Any]]:
    """Read an episode file (``.json`` or ``.json.gz``): ``(episodes, split, generator info)``."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"episode file {path} does not exist; make one with 'platform episodes generate'")
    raw = path.read_bytes()
    try:
        doc = json.loads(gzip.decompress(raw) if raw[:2] == b"\x1f\x8b" else raw)
    except (OSError, ValueError) as err:
        raise UserError(f"{path}: not valid (gzipped) JSON: {err}") from err
    return from_dict(doc, str(path))


def load(path: str | Path) -> list[Episode]:
    """Read an episode file (``.json`` or ``.json.gz``)."""
    return load_with_info(path)[0]
