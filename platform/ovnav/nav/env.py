"""The open-vocabulary ObjectNav environment (Gymnasium API) on the MuJoCo Create 3 world.

    env = ObjectNavEnv(EnvConfig(episodes="scenes/episodes/val_unseen.json.gz", teacher="expert"))
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(Action.MOVE_FORWARD)

Observation (dict): ``rgb`` (H, W, 3) uint8 of the camera profile; ``goal_mask`` (H, W) uint8 0/1, the
union of every instance of the goal category from the segmentation pass; ``goal_embedding`` (D,)
float32 (the text encoder's embedding of the goal text, computed once per distinct text);
``prev_action`` int (0 at episode start, else action + 1); ``bumped`` int 1 when that action was a
blocked forward move (what the Create 3's bumper reports), else 0; ``goal_text`` str; ``depth_m`` (H, W)
float32, metres along the optical axis (the segmentation pass's depth buffer; the far clipping distance where
nothing is drawn), the same key and units as the robot's ZED X depth (``ovnav.hal``); ``odom.x_m``, ``odom.y_m``,
``odom.yaw_rad`` () float64 arrays, the true pose under the robot's odometry keys (the wheel odometry with
``EnvConfig.odometry_noise``); ``visits`` int, the step's code in
``ovnav.nav.visits`` (back where it was, facing where it came from); ``turns`` int, the step's code in
``ovnav.nav.turns`` (how many turns since the robot last moved forward); ``episode_pose`` (3,) float32, the pose
in the episode's start frame [forward_m, left_m, heading_rad] (``ovnav.nav.episode_pose``: GPS and compass).

Info: ``episode_id``, ``scene``, ``goal_text``, ``step``, ``distance_to_goal_m`` (geodesic to the nearest
viewpoint), ``success``, ``spl``, ``collisions`` (blocked forward moves so far), ``collided`` (this
step), ``path_m``, ``closest_distance_m`` (the least ``distance_to_goal_m`` so far),
``goal_first_seen_step`` (the first step whose ground-truth goal mask covered ``SIGHTED_FRACTION`` of
the frame, 0 for the start; None while the goal has not been in view), ``reward_terms`` and, when a
teacher is configured, ``teacher_action`` (what it would do in the state just observed, for DAgger
labels), and with ``EnvConfig.goal_heading`` also ``goal_heading`` (``ovnav.nav.goal_heading``: which way the
goal's shortest path leaves, the target of the goal-heading auxiliary loss).

One step: the action runs closed-loop in the physics (``World.execute``), then one render with the
RGB and segmentation passes (the depth comes with the latter's read-back), then the O(1) distance lookup
and the reward. STOP
ends the episode (terminated); after ``max_steps`` steps it is truncated. Each goal set's distance
field is computed once (first episode that uses it) and cached; a scene's world, renderer and grid
are built when an episode first needs that scene.
"""

import math
import string
import warnings
from collections import OrderedDict
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from ovnav.nav import metrics
from ovnav.nav.episode_pose import EpisodePose
from ovnav.nav.episodes import Episode, load_with_info
from ovnav.nav.generate import compile_scene, planning_graph, scene_grid, scene_sha256
from ovnav.nav.geodesic import DistanceField, cells_of_points
from ovnav.nav.goal_heading import goal_heading_code
from ovnav.nav.reward import RewardConfig, RewardTracker, mask_area_units
from ovnav.nav.teachers import SIGHTED_FRACTION, PrivilegedState, Teacher, build_teacher
from ovnav.nav.turns import CODES as TURN_CODES, TurnCount
from ovnav.nav.visits import CODES as VISIT_CODES, visit_code
from ovnav.scenes.labels import label_model
from ovnav.scenes.library import resolve_scene
from ovnav.scenes.vocabulary import VOCABULARY, category_id
from ovnav.sim.actions import NAV_ACTIONS, Action, prev_action_token
from ovnav.sim.camera import CameraProfile, profile
from ovnav.sim.odometry import OdometryNoise

GOAL_TEXT_CHARSET = string.ascii_letters + string.digits + " -'_,."
GOAL_TEXT_MAX_CHARS = 96


@dataclass(frozen=True)
class EnvConfig:
    episodes: str
    """Path of an episode file (``platform episodes generate``)."""
    camera: str = "ovon"
    image_size_px: tuple[int, int] | None = None
    """(width, height) to render at instead of the profile's (same FOV); the reward's mask area is
    rescaled to 640 x 360 either way."""
    max_steps: int = metrics.MAX_EPISODE_STEPS
    reward: RewardConfig = field(default_factory=RewardConfig)
    text_encoder: str = "minilm"
    teacher: str | None = None
    """A ``TEACHERS`` name (``expert``, ``expert-tolerant``, ``expert-sighted``, ``shortest-path``,
    ``random``) or None: puts ``teacher_action`` into every info."""
    goal_heading: bool = False
    """With a teacher, also put ``goal_heading`` (``ovnav.nav.goal_heading``) into every info: the target of the
    goal-heading auxiliary loss (``platform train --goal-heading-loss-coef``); off, the step does not compute it."""
    look_actions: bool = False
    """Also offer LOOK_UP / LOOK_DOWN (action space of 6 instead of 4)."""
    episode_order: str = "random"
    """``random`` (drawn with the env's seeded generator) or ``sequential`` (file order, cycling)."""
    odometry_noise: OdometryNoise | None = None
    """None: the ``odom.*`` keys are the true pose. Set: the world integrates its wheel ticks with this slip and
    noise (``ovnav.sim.odometry``), every action runs closed loop on that drifting estimate, as on the robot, and the
    ``odom.*`` keys report it (``visits`` and ``episode_pose`` stay on the true pose, the simulator's GPS + compass);
    each ``reset(seed=...)`` reseeds the noise from the env's generator, so an episode drifts the same way whatever
    ran before it."""
    max_loaded_scenes: int = 4
    """Scenes kept loaded (world, renderer, grids), least recently used evicted first: switching
    to a loaded scene is a reset (tens of ms) instead of a load (about 1 s)."""


def embed_goal_texts(texts: list[str], encoder_name: str) -> dict[str, np.ndarray]:
    """Text -> (D,) float32 embedding for ``texts`` and every vocabulary name and synonym, each
    distinct text encoded once (the per-vocabulary cache the env and its workers share)."""
    from ovnav.policy.text_encoder import build_text_encoder

    vocabulary_texts = [t for c in VOCABULARY for t in (c.name, *c.synonyms)]
    unique = sorted(set(texts) | set(vocabulary_texts))
    vectors = build_text_encoder(encoder_name).encode(unique)
    return {t: np.asarray(v, np.float32) for t, v in zip(unique, vectors)}


@dataclass
class _Scene:
    """A loaded scene: the world with the robot, its renderer and the geodesic grid."""

    name: str
    world: object
    renderer: object
    grid: object
    graph: object
    planning_graph: object
    """The graph teachers plan on: roomy navigable cells (``generate.roomy_navigable``) with
    clearance costs."""
    instance_xy_m: dict[str, np.ndarray]
    fields: dict = field(default_factory=dict)
    """Goal-set key -> (geodesic field, planning field), computed once per goal set."""


class ObjectNavEnv(gym.Env):
    """Object-goal navigation episodes from a file, in the MuJoCo world (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, config: EnvConfig, episodes: list[Episode] | None = None,
                 goal_embeddings: dict[str, np.ndarray] | None = None, world_seed: int = 0):
        self.config = config
        self.scene_digests: dict[str, str] = {}
        self._warned: set[str] = set()
        if episodes is None:
            episodes, _, info = load_with_info(config.episodes)
            self.scene_digests = dict(info.get("scene_sha256", {}))
        self.episodes = episodes
        if not self.episodes:
            raise ValueError(f"{config.episodes}: no episodes")
        cam = profile(config.camera)
        if config.image_size_px is not None:
            cam = cam.with_resolution(*config.image_size_px)
        self.camera: CameraProfile = cam
        texts = [e.goal_text for e in self.episodes]
        if goal_embeddings is None or any(t not in goal_embeddings for t in texts):
            goal_embeddings = {**(goal_embeddings or {}), **embed_goal_texts(texts, config.text_encoder)}
        self.goal_embeddings = goal_embeddings
        dim = len(next(iter(self.goal_embeddings.values())))
        h, w = cam.height_px, cam.width_px
        self.observation_space = gym.spaces.Dict({
            "rgb": gym.spaces.Box(0, 255, (h, w, 3), np.uint8),
            "goal_mask": gym.spaces.Box(0, 1, (h, w), np.uint8),
            "goal_embedding": gym.spaces.Box(-1.0, 1.0, (dim,), np.float32),
            "prev_action": gym.spaces.Discrete(7),
            "bumped": gym.spaces.Discrete(2),
            "goal_text": gym.spaces.Text(GOAL_TEXT_MAX_CHARS, min_length=1, charset=GOAL_TEXT_CHARSET),
            "depth_m": gym.spaces.Box(0.0, np.inf, (h, w), np.float32),
            "odom.x_m": gym.spaces.Box(-np.inf, np.inf, (), np.float64),
            "odom.y_m": gym.spaces.Box(-np.inf, np.inf, (), np.float64),
            "odom.yaw_rad": gym.spaces.Box(-np.pi, np.pi, (), np.float64),
            "visits": gym.spaces.Discrete(VISIT_CODES),
            "turns": gym.spaces.Discrete(TURN_CODES),
            "episode_pose": gym.spaces.Box(np.array([-np.inf, -np.inf, -np.pi], np.float32),
                                           np.array([np.inf, np.inf, np.pi], np.float32), (3,), np.float32),
        })
        self.action_space = gym.spaces.Discrete(6 if config.look_actions else len(NAV_ACTIONS))
        self.render_mode = "rgb_array"
        self.world_seed = world_seed
        self.teacher: Teacher | None = build_teacher(config.teacher, world_seed) if config.teacher else None
        self._scene: _Scene | None = None
        self._loaded: OrderedDict[str, _Scene] = OrderedDict()
        self._tracker = RewardTracker(config.reward)
        self._next_index = 0
        self.episode: Episode | None = None
        self.trajectory_xy_m: list[tuple[float, float]] = []
        self._turn_count = TurnCount()
        self._episode_pose = EpisodePose()
        self._last_rgb: np.ndarray | None = None
        self._goal_view_fraction = 0.0
        self._goal_first_seen_step: int | None = None

    # -- scenes and goals -------------------------------------------------------------------------
    def _load_scene(self, name: str) -> _Scene:
        from ovnav.sim.renderer import CameraRenderer
        from ovnav.sim.world import World

        if name in self._loaded:
            self._loaded.move_to_end(name)
            self._scene = self._loaded[name]
            return self._scene
        while len(self._loaded) >= max(1, self.config.max_loaded_scenes):
            _close(self._loaded.popitem(last=False)[1])
        self._check_scene_digest(name)
        world = World(resolve_scene(name), camera=self.camera, seed=self.world_seed,
                      odometry_noise=self.config.odometry_noise)
        renderer = CameraRenderer(world.model, world.camera_name, self.camera.width_px, self.camera.height_px,
                                  world.labels, depth=True, segmentation=True)
        grid, graph = scene_grid(name)
        model, data = compile_scene(name)
        labels = label_model(model, name)
        centres = {inst.name: data.geom_xpos[list(inst.geom_ids), :2].mean(axis=0) for inst in labels.instances}
        planning = planning_graph(grid)
        self._scene = _Scene(name, world, renderer, grid, graph, planning, centres)
        self._loaded[name] = self._scene
        return self._scene

    def _check_scene_digest(self, name: str) -> None:
        """Warn once per scene when the file differs from the one the episodes were made in."""
        recorded = self.scene_digests.get(name)
        if recorded and recorded != scene_sha256(name) and name not in self._warned:
            self._warned.add(name)
            warnings.warn(f"{self.config.episodes}: scene {name!r} changed since its episodes were generated; "
                          "viewpoints and distances may be stale: regenerate with 'platform episodes generate'")

    def _fields_of(self, episode: Episode) -> tuple[DistanceField, DistanceField]:
        """(geodesic field, teachers' planning field) of the episode's goal set, computed once."""
        key, scene = episode.goal_set.key, self._scene
        if key not in scene.fields:
            cells = cells_of_points(scene.grid, episode.goal_set.all_viewpoints_xy_m())
            scene.fields[key] = (DistanceField(scene.grid, scene.graph.distance_field(cells)),
                                 DistanceField(scene.grid, scene.planning_graph.distance_field(cells)))
        return scene.fields[key]

    def _choose(self, options: dict | None) -> Episode:
        options = options or {}
        if "episode_id" in options:
            matches = [e for e in self.episodes if e.episode_id == options["episode_id"]]
            if not matches:
                raise KeyError(f"no episode {options['episode_id']!r} in {self.config.episodes}")
            return matches[0]
        if "episode_index" in options:
            return self.episodes[int(options["episode_index"]) % len(self.episodes)]
        if self.config.episode_order == "sequential":
            episode = self.episodes[self._next_index % len(self.episodes)]
            self._next_index += 1
            return episode
        return self.episodes[int(self.np_random.integers(len(self.episodes)))]

    # -- Gymnasium API ----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        scene = self._begin(self._choose(options))
        episode = self.episode
        odometry_seed = int(self.np_random.integers(2**63)) if self.config.odometry_noise is not None else None
        scene.world.reset(episode.start_xy_m[0], episode.start_xy_m[1], episode.start_yaw_rad, odometry_seed)
        self._steps, self._collisions, self._path_m = 0, 0, 0.0
        self._done, self._success, self._last_collided = False, False, False
        self._goal_first_seen_step = None
        x, y, _ = scene.world.pose()
        self.trajectory_xy_m = [(x, y)]
        self._episode_pose.reset()
        obs, area = self._observe(None, False)
        self._distance_m = self._goal_field.at(x, y)
        self._tracker.reset(self._distance_m, area)
        if self.teacher is not None:
            self.teacher.reset(self.privileged_state())
        return obs, self._info(None)

    def step(self, action):
        if self.episode is None or self._done:
            raise RuntimeError("step() called before reset() or after the episode ended; call reset()")
        action = Action(int(action))
        if not self.action_space.contains(int(action)):
            raise ValueError(f"action {int(action)} is outside the action space {self.action_space}")
        world = self._scene.world
        x0, y0, _ = world.pose()
        collided = False
        if action != Action.STOP:
            result = world.execute(action)
            collided = result.bumped
        x, y, _ = world.pose()
        self._steps += 1
        self._collisions += int(collided)
        self._last_collided = collided
        self._path_m += math.hypot(x - x0, y - y0)
        self.trajectory_xy_m.append((x, y))
        stopped = action == Action.STOP
        self._success = metrics.is_success(stopped, (x, y), self._viewpoints)
        self._distance_m = self._goal_field.at(x, y)
        obs, area = self._observe(action, collided)
        terms = self._tracker.step(self._distance_m, area, collided, self._success)
        terminated = stopped
        truncated = not stopped and self._steps >= self.config.max_steps
        self._done = terminated or truncated
        info = self._info(terms, collided)
        return obs, float(terms.total), terminated, truncated, info

    def render(self):
        return self._last_rgb

    def get_state(self) -> dict | None:
        """The episode in flight as plain data (numbers, strings, numpy arrays): which episode, the
        world (physics, controller, odometry), the counters, the reward's bests, the teacher's memory,
        the env's random generator and its place in a sequential order. ``set_state`` on an env made
        with the same config and episodes continues it exactly. Before the first ``reset``: None."""
        if self.episode is None:
            return None
        return {
            "episode_id": self.episode.episode_id,
            "world": self._scene.world.get_state(),
            "counters": {"steps": self._steps, "collisions": self._collisions, "path_m": self._path_m,
                         "done": self._done, "success": self._success, "last_collided": self._last_collided,
                         "distance_m": float(self._distance_m), "next_index": self._next_index,
                         "goal_first_seen_step": self._goal_first_seen_step, "turns": self._turn_count.turns},
            "trajectory_xy_m": np.asarray(self.trajectory_xy_m, np.float64),
            "start_pose": self._episode_pose.start_xy_yaw,
            "reward": {"best_distance_m": self._tracker.best_distance_m, "best_area": self._tracker.best_area},
            "teacher": None if self.teacher is None else self.teacher.get_state(),
            "np_random": self.np_random.bit_generator.state,
        }

    def set_state(self, state: dict | None) -> None:
        """Continue the episode saved by ``get_state`` (loads its scene when needed); the observation
        of that moment is not re-rendered: the caller kept it. None (no episode yet) changes nothing."""
        if state is None:
            return
        self._begin(self._choose({"episode_id": state["episode_id"]}))
        self._scene.world.set_state(state["world"])
        c = state["counters"]
        self._steps, self._collisions, self._path_m = int(c["steps"]), int(c["collisions"]), float(c["path_m"])
        self._done, self._success = bool(c["done"]), bool(c["success"])
        self._last_collided, self._distance_m = bool(c["last_collided"]), float(c["distance_m"])
        self._next_index = int(c["next_index"])
        self._goal_first_seen_step = c.get("goal_first_seen_step")
        self._turn_count.turns = int(c.get("turns", 0))
        self.trajectory_xy_m = [(float(x), float(y)) for x, y in np.asarray(state["trajectory_xy_m"])]
        start = state.get("start_pose") or (*self.episode.start_xy_m, self.episode.start_yaw_rad)
        self._episode_pose.start_xy_yaw = tuple(float(v) for v in start)
        self._tracker.best_distance_m = float(state["reward"]["best_distance_m"])
        self._tracker.best_area = float(state["reward"]["best_area"])
        self.np_random.bit_generator.state = state["np_random"]
        if self.teacher is not None and state["teacher"] is not None:
            self.teacher.set_state(state["teacher"], self.privileged_state())

    @property
    def world(self):
        """The current scene's ``World`` (after ``reset``)."""
        return self._scene.world

    @property
    def renderer(self):
        """The current scene's ``CameraRenderer`` (RGB + segmentation passes)."""
        return self._scene.renderer

    def close(self):
        self._close_scene()

    # -- internals --------------------------------------------------------------------------------
    def _begin(self, episode: Episode) -> _Scene:
        """Make ``episode`` current: its scene loaded, its goal fields, viewpoints and instances."""
        scene = self._load_scene(episode.scene)
        self.episode = episode
        self._goal_field, self._planning_field = self._fields_of(episode)
        self._viewpoints = episode.goal_set.all_viewpoints_xy_m()
        names = [n for n in episode.goal_instances if n in scene.instance_xy_m]
        self._instance_xy = np.array([scene.instance_xy_m[n] for n in names]).reshape(-1, 2)
        self._category_id = category_id(episode.goal_category)
        return scene

    def _observe(self, action: Action | None, collided: bool) -> tuple[dict, float]:
        frame = self._scene.renderer.render(self._scene.world.data)
        mask = (frame.category_id == self._category_id).astype(np.uint8)
        self._last_rgb = frame.rgb
        self._goal_view_fraction = float(mask.mean())
        if self._goal_first_seen_step is None and self._goal_view_fraction >= SIGHTED_FRACTION:
            self._goal_first_seen_step = self._steps
        prev_action = prev_action_token(action)
        obs = {
            "rgb": frame.rgb,
            "goal_mask": mask,
            "goal_embedding": self.goal_embeddings[self.episode.goal_text].copy(),
            "prev_action": prev_action,
            "bumped": int(collided),
            "turns": self._turn_count.observe(prev_action, int(collided)),
            "goal_text": self.episode.goal_text,
            "depth_m": frame.depth_m,
            **self._odometry(),
        }
        return obs, mask_area_units(int(mask.sum()), *mask.shape, self.config.reward)

    def _odometry(self) -> dict:
        """The robot's pose as the robot's odometry keys (``ovnav.hal.contract``; exact unless
        ``EnvConfig.odometry_noise`` is set), the step's ``visits`` code against the episode's earlier positions
        (``ovnav.nav.visits``) and the pose in the episode's start frame (``ovnav.nav.episode_pose``)."""
        world = self._scene.world
        x, y, yaw = (float(v) for v in world.pose())
        odom = world.odometry() if self.config.odometry_noise is not None else (x, y, yaw)
        return {"odom.x_m": np.array(odom[0]), "odom.y_m": np.array(odom[1]), "odom.yaw_rad": np.array(odom[2]),
                "visits": visit_code(self.trajectory_xy_m[:-1], x, y, yaw),
                "episode_pose": self._episode_pose.observe(x, y, yaw)}

    def _info(self, terms, collided: bool = False) -> dict:
        ep = self.episode
        info = {
            "episode_id": ep.episode_id,
            "scene": ep.scene,
            "goal_text": ep.goal_text,
            "category": ep.goal_set.category,
            "step": self._steps,
            "distance_to_goal_m": float(self._distance_m),
            "success": bool(self._success),
            "spl": metrics.spl(self._success, ep.geodesic_distance_m, self._path_m),
            "collisions": self._collisions,
            "collided": collided,
            "path_m": self._path_m,
            "geodesic_distance_m": ep.geodesic_distance_m,
            "closest_distance_m": float(self._tracker.best_distance_m),
            "goal_first_seen_step": self._goal_first_seen_step,
        }
        if terms is not None:
            info["reward_terms"] = {k: getattr(terms, k) for k in
                                    ("slack", "collision", "success", "semantic_distance", "semantic_area")}
        if self.teacher is not None and not self._done:
            state = self.privileged_state()
            info["teacher_action"] = int(self.teacher.act(state))
            if self.config.goal_heading:
                info["goal_heading"] = goal_heading_code(state)
        return info

    def stop_would_succeed(self) -> bool:
        """Whether a STOP from the current pose would be a success (within the radius of a goal viewpoint)."""
        x, y, _ = self._scene.world.pose()
        return metrics.is_success(True, (x, y), self._viewpoints)

    def privileged_state(self) -> PrivilegedState:
        """Ground truth for teachers: true pose, grid, goal field, viewpoints, instance centres."""
        return PrivilegedState(
            pose=tuple(float(v) for v in self._scene.world.pose()),
            grid=self._scene.grid,
            graph=self._scene.graph,
            goal_field=self._goal_field,
            planning_graph=self._scene.planning_graph,
            planning_field=self._planning_field,
            episode=self.episode,
            viewpoints_xy_m=self._viewpoints,
            instance_xy_m=self._instance_xy,
            hfov_deg=self.camera.hfov_deg,
            step=self._steps,
            last_collided=self._last_collided,
            goal_view_fraction=self._goal_view_fraction,
        )

    def _close_scene(self) -> None:
        while self._loaded:
            _close(self._loaded.popitem()[1])
        self._scene = None


def _close(scene: _Scene) -> None:
    """Free a loaded scene's renderer (GL context) and world."""
    scene.renderer.close()
    close = getattr(scene.world, "close", None)
    if close is not None:
        close()
