"""Generating solvable object-goal episodes for a split from a set of scenes.

Per scene (compiled without the robot): the occupancy grid, its largest navigable component, and for
every labelled category the goal set (instances with at least one viewpoint in that component). The
split decides the categories and the goal text:

- ``train`` and ``val_seen``: seen categories, goal text = the category name;
- ``val_seen_synonyms``: seen categories that have synonyms, goal text = one synonym;
- ``val_unseen``: the held-out (unseen) categories, goal text = the name.

The task's navigable set is the *roomy* navigable cells (navigable with all 8 neighbours navigable,
a 5 cm margin on the exact robot-disc grid): a passage one cell wide is on the exact grid but not
drivable with 30 deg turns and 0.25 m steps. Geodesic distances (episode files, reward, SPL) run
on the roomy cells; starts and viewpoints lie on their largest component.

Each episode draws a scene, then a category present there, then a start cell on the component whose
geodesic distance to the nearest viewpoint lies in ``[min_distance_m, max_distance_m]``, and a yaw;
everything comes from one ``numpy`` generator seeded with ``seed``, so a seed gives the same file.
Every episode is solvable: its start is navigable and its geodesic distance is finite.
"""

import hashlib
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np
from scipy import ndimage

from ovnav.errors import UserError
from ovnav.paths import SCENES_DIR
from ovnav.nav.episodes import SPLITS, Episode, GoalSet
from ovnav.nav.geodesic import GridGraph, cells_of_points, clearance_cost
from ovnav.nav.viewpoints import ViewpointConfig, instance_viewpoints
from ovnav.scenes import vocabulary
from ovnav.scenes.labels import label_model
from ovnav.scenes.library import resolve_scene
from ovnav.scenes.occupancy import OccupancyGrid, occupancy_grid
from ovnav.sim.camera import profile


@dataclass(frozen=True)
class GenerateConfig:
    split: str
    n: int
    seed: int = 0
    min_distance_m: float = 1.0
    max_distance_m: float = 30.0
    min_start_clearance_m: float = 0.25
    """Starts keep this much room (cell centre to the nearest blocked cell): not pressed to a wall."""
    camera: str = "ovon"
    viewpoints: ViewpointConfig | None = None
    """None: 1 m from the surface, seen from the camera profile's height and vertical FOV."""


@dataclass
class SceneTask:
    """What episodes need of one scene: grid, graph, reachable cells and goal sets by category."""

    name: str
    grid: OccupancyGrid
    graph: GridGraph
    reachable: np.ndarray
    clearance_m: np.ndarray
    """(H, W) metres from each cell centre to the nearest blocked cell centre."""
    goal_sets: dict[str, GoalSet] = field(default_factory=dict)


def compile_scene(scene: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The scene alone (no robot), with kinematics computed."""
    path = resolve_scene(scene)
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:
        raise UserError(f"scene {path} does not compile: {err}") from err
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


@lru_cache(maxsize=16)
def scene_grid(scene: str) -> tuple[OccupancyGrid, GridGraph]:
    """The occupancy grid and the task's geodesic graph (over its roomy cells) for a scene (cached
    per process)."""
    model, _ = compile_scene(scene)
    grid = occupancy_grid(model)
    return grid, GridGraph(roomy_navigable(grid), grid.resolution_m)


def planning_graph(grid: OccupancyGrid) -> GridGraph:
    """The graph teachers plan on: the roomy cells with clearance costs (``geodesic.clearance_cost``)."""
    return GridGraph(roomy_navigable(grid), grid.resolution_m,
                     clearance_cost(grid.free, grid.resolution_m, grid.robot_radius_m))


def scene_sha256(scene: str) -> str:
    """Digest of the scene file, recorded in episode files so stale episodes can be detected."""
    return hashlib.sha256(resolve_scene(scene).read_bytes()).hexdigest()


def roomy_navigable(grid: OccupancyGrid) -> np.ndarray:
    """(H, W) bool: navigable cells whose 8 neighbours are navigable too."""
    return ndimage.binary_erosion(grid.navigable, structure=np.ones((3, 3), bool), border_value=0)


def largest_component(mask: np.ndarray) -> np.ndarray:
    """(H, W) bool: the largest 8-connected component of ``mask``."""
    labels, count = ndimage.label(mask, structure=np.ones((3, 3), bool))
    if count == 0:
        return np.zeros_like(mask)
    return labels == 1 + int(np.argmax(np.bincount(labels.ravel())[1:]))


def viewpoint_config(camera: str, config: ViewpointConfig | None = None) -> ViewpointConfig:
    if config is not None:
        return config
    cam = profile(camera)
    return ViewpointConfig(camera_height_m=cam.mount_height_m, vfov_deg=cam.vfov_deg)


def scene_task(scene: str, camera: str = "ovon", config: ViewpointConfig | None = None) -> SceneTask:
    """Grid, reachable component and per-category goal sets of ``scene``."""
    model, data = compile_scene(scene)
    grid, graph = scene_grid(scene)
    reachable = largest_component(roomy_navigable(grid))
    labels = label_model(model, str(scene))
    vp_config = viewpoint_config(camera, config)
    clearance_m = ndimage.distance_transform_edt(grid.free) * grid.resolution_m
    task = SceneTask(scene, grid, graph, reachable, clearance_m)
    by_category: dict[str, list[tuple[str, np.ndarray]]] = {}
    for inst in labels.instances:
        vps = instance_viewpoints(model, data, grid, inst, reachable, vp_config)
        if len(vps):
            by_category.setdefault(inst.category.name, []).append((inst.name, vps))
    for name, found in sorted(by_category.items()):
        task.goal_sets[name] = GoalSet(scene, name, tuple(n for n, _ in found), tuple(v for _, v in found))
    return task


def split_categories(split: str) -> tuple[vocabulary.Category, ...]:
    if split not in SPLITS:
        raise UserError(f"unknown split {split!r}; choose one of: {', '.join(SPLITS)}")
    if split == "val_unseen":
        return vocabulary.categories(vocabulary.UNSEEN)
    seen = vocabulary.categories(vocabulary.SEEN)
    return tuple(c for c in seen if c.synonyms) if split == "val_seen_synonyms" else seen


def goal_text(split: str, category: vocabulary.Category, rng: np.random.Generator) -> str:
    if split == "val_seen_synonyms":
        return str(category.synonyms[int(rng.integers(len(category.synonyms)))])
    return category.name


def generate(scenes: list[str], config: GenerateConfig) -> list[Episode]:
    """``config.n`` episodes of ``config.split`` spread over ``scenes`` (see the module docstring)."""
    if config.n < 1:
        raise UserError(f"--n must be at least 1, got {config.n}")
    wanted = {c.name for c in split_categories(config.split)}
    tasks = []
    for scene in scenes:
        task = scene_task(scene, config.camera, config.viewpoints)
        task.goal_sets = {k: v for k, v in task.goal_sets.items() if k in wanted}
        if task.goal_sets:
            tasks.append(task)
    if not tasks:
        raise UserError(
            f"none of the scenes {', '.join(scenes)} holds a reachable object of a {config.split} category; "
            "pick scenes that contain them (see 'platform scenes list')"
        )
    rng = np.random.default_rng(config.seed)
    fields = {}
    episodes: list[Episode] = []
    failures = 0
    while len(episodes) < config.n:
        task = tasks[int(rng.integers(len(tasks)))]
        names = sorted(task.goal_sets)
        gs = task.goal_sets[names[int(rng.integers(len(names)))]]
        if gs.key not in fields:
            fields[gs.key] = task.graph.distance_field(cells_of_points(task.grid, gs.all_viewpoints_xy_m()))
        start = _sample_start(task, fields[gs.key], config, rng)
        if start is None:
            failures += 1
            if failures > 20 * config.n:
                raise UserError(f"could not place starts {config.min_distance_m}-{config.max_distance_m} m from "
                                f"goals in {', '.join(scenes)}; lower --min-distance")
            continue
        (x, y), distance_m = start
        category = vocabulary.by_key(gs.category)
        episodes.append(Episode(
            episode_id=f"{config.split}-{len(episodes):06d}",
            goal_set=gs,
            goal_text=goal_text(config.split, category, rng),
            start_xy_m=(x, y),
            start_yaw_rad=float(rng.uniform(-math.pi, math.pi)),
            geodesic_distance_m=distance_m,
            split=config.split,
        ))
    return episodes


def _sample_start(task: SceneTask, values_m: np.ndarray, config: GenerateConfig,
                  rng: np.random.Generator) -> tuple[tuple[float, float], float] | None:
    ok = task.reachable & (values_m >= config.min_distance_m) & (values_m <= config.max_distance_m)
    ok &= task.clearance_m >= config.min_start_clearance_m
    rows, cols = np.nonzero(ok)
    if len(rows) == 0:
        return None
    k = int(rng.integers(len(rows)))
    return task.grid.cell_to_world(int(rows[k]), int(cols[k])), float(values_m[rows[k], cols[k]])


def scene_names(spec: list[str]) -> list[str]:
    """Scenes from the command line: names, files, or directories (every ``*.xml`` inside)."""
    out = []
    for item in spec:
        path = Path(item)
        if path.is_dir():
            found = sorted(path.glob("*.xml"))
            if not found:
                raise UserError(f"--scenes {item}: the directory holds no .xml scene")
        else:
            found = [resolve_scene(item)]
        out.extend(_short_name(p) for p in found)
    return out


def _short_name(path: Path) -> str:
    """A scene under ``scenes/`` by its name there (``apartment_0``, ``train/apartment_6``: portable
    across checkouts), any other by its absolute path."""
    path = path.resolve()
    if path.is_relative_to(SCENES_DIR.resolve()):
        return path.relative_to(SCENES_DIR.resolve()).with_suffix("").as_posix()
    return str(path)
