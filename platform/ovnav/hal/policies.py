"""What drives the loop: a navigation policy that maps an observation to a discrete action.

The kinds: ``random`` (a seeded baseline), ``expert`` (the nav helper's privileged teacher; sim
only, it reads the true pose and the scene's grid) and a checkpoint directory of an OVSegDT policy
(``ovnav.policy.checkpoint``), run with the policy package's ``NavigationPolicy`` (the cached window
of 100 steps). Every policy gets the navigation observation of ``ovnav.nav.env`` (``rgb``,
``goal_mask``, ``goal_embedding``, ``prev_action``, ``goal_text``) plus the robot's own keys, and
returns a ``Decision`` with the action probabilities and value when it has them (recorded in MCAP).
"""

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ovnav.errors import UserError
from ovnav.paths import DEFAULT_POLICY, resolve_policy_path
from ovnav.sim.actions import Action
from ovnav.sim.camera import ZEDX, CameraProfile
from ovnav.sim.camera import profile as camera_profile

@dataclass(frozen=True)
class Decision:
    action: Action
    probs: np.ndarray | None = None
    """(A,) action probabilities, or None for a teacher."""
    value: float | None = None


class NavPolicy(Protocol):
    name: str
    text_encoder: str | None
    """The goal-embedding encoder the policy was trained with (None: it needs no embedding)."""

    def reset(self, goal_text: str) -> None: ...

    def act(self, obs: dict[str, Any]) -> Decision: ...


class ExpertPolicy:
    """The privileged teacher (``ovnav.nav.teachers``) on a ``SimRobot``: the paper's frontier explorer."""

    text_encoder = None

    def __init__(self, robot, teacher: str = "expert", seed: int = 0):
        from ovnav.nav.teachers import build_teacher

        if not hasattr(robot, "world"):
            raise UserError("--policy expert needs the true pose and map: it runs only with --backend sim")
        self.robot = robot
        self.name = teacher
        self.teacher = build_teacher(teacher, seed)
        self._task = None
        self._planning_graph = None
        self._state = None

    def reset(self, goal_text: str) -> None:
        from ovnav.hal.sim_robot import scene_goals
        from ovnav.nav.episodes import Episode
        from ovnav.nav.generate import compile_scene, planning_graph
        from ovnav.nav.geodesic import DistanceField, cells_of_points
        from ovnav.nav.teachers import PrivilegedState
        from ovnav.scenes.labels import label_model
        from ovnav.scenes.vocabulary import resolve

        if self._task is None:
            self._task = scene_goals(self.robot.scene, self.robot.camera_profile.name)
        category = resolve(goal_text)
        if category is None or category.name not in self._task.goal_sets:
            present = ", ".join(sorted(self._task.goal_sets)) or "none"
            raise UserError(f"--goal {goal_text!r}: no reachable object of that category in scene "
                            f"{self.robot.scene!r}; objects there: {present}")
        goal_set = self._task.goal_sets[category.name]
        grid, graph = self._task.grid, self._task.graph
        if self._planning_graph is None:
            self._planning_graph = planning_graph(grid)
        cells = cells_of_points(grid, goal_set.all_viewpoints_xy_m())
        field = DistanceField(grid, graph.distance_field(cells))
        pose = tuple(float(v) for v in self.robot.world.pose())
        episode = Episode("run", goal_set, goal_text, (pose[0], pose[1]), pose[2], float(field.at(pose[0], pose[1])),
                          "run")
        model, data = compile_scene(self.robot.scene)
        centres = [data.geom_xpos[list(inst.geom_ids), :2].mean(axis=0)
                   for inst in label_model(model, self.robot.scene).instances if inst.name in goal_set.instances]
        self._state = PrivilegedState(
            pose=pose, grid=grid, graph=graph, goal_field=field, planning_graph=self._planning_graph,
            planning_field=DistanceField(grid, self._planning_graph.distance_field(cells)), episode=episode,
            viewpoints_xy_m=goal_set.all_viewpoints_xy_m(), instance_xy_m=np.array(centres).reshape(-1, 2),
            hfov_deg=self.robot.camera_profile.hfov_deg, step=0)
        self.teacher.reset(self._state)

    def act(self, obs: dict[str, Any]) -> Decision:
        self._state.pose = tuple(float(v) for v in self.robot.world.pose())
        mask = obs.get("goal_mask")
        self._state.goal_view_fraction = 0.0 if mask is None else float(np.asarray(mask, bool).mean())
        action = self.teacher.act(self._state)
        self._state.step += 1
        return Decision(Action(int(action)))


class RandomPolicy:
    """Uniform over the four navigation actions, seeded: a baseline that needs no privileged state."""

    name = "random"
    text_encoder = None

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)

    def reset(self, goal_text: str) -> None:
        pass

    def act(self, obs: dict[str, Any]) -> Decision:
        return Decision(Action(int(self.rng.integers(4))), np.full(4, 0.25), None)


class CheckpointPolicy:
    """A trained OVSegDT checkpoint through the policy package's ``NavigationPolicy`` (greedy at
    ``temperature`` 0, else drawing from softmax(logits / temperature))."""

    def __init__(self, path: str | Path, temperature: float = 0.0, seed: int = 0, predicted_masks: bool = False,
                 camera: CameraProfile | None = None):
        from ovnav.policy.navigator import NavigationPolicy

        self.name = Path(path).name
        self.policy = NavigationPolicy(path, temperature=temperature, seed=seed, predicted_masks=predicted_masks,
                                       camera=camera)
        self.config = self.policy.config
        self.text_encoder = self.config.text_encoder

    def reset(self, goal_text: str) -> None:
        self.policy.reset()

    def act(self, obs: dict[str, Any]) -> Decision:
        action, probs, value = self.policy.decide(obs)
        return Decision(Action(action), probs, value)


def takes_depth(name: str | None) -> bool:
    """Whether the policy ``name`` (as ``build_policy`` takes it) reads the depth image: a checkpoint with the
    goal-depth or the free-space input, the arrival STOP or the depth explorer (``PolicyConfig.goal_depth_input``,
    ``free_space_input``, ``arrival_stop_m``, ``explore_until_seen``, ``approach_seen_goal``). Reads the checkpoint's
    config only."""
    from ovnav.nav.teachers import TEACHERS

    name = name or DEFAULT_POLICY
    if name == "random" or name in TEACHERS:
        return False
    from ovnav.policy.checkpoint import read_config

    config = read_config(resolve_policy_path(name))
    return (config.goal_depth_input or config.free_space_input or config.arrival_stop_m is not None
            or config.explore_until_seen or config.approach_seen_goal)


def policy_camera(robot) -> CameraProfile | None:
    """The camera whose frames the policy gets on ``robot`` (field of view and mount height, which place the arrival
    STOP's and the depth explorer's points): the sim robot's profile; on the robot the ZED X at
    ``[zedx].mount_height_m``, its frames cut to ``[zedx].crop_to``'s view (the whole nominal ZED X view with
    ``none``); a recording's, from its ``/run`` message. None when the robot does not say (the policy then keeps its
    config's)."""
    profile = getattr(robot, "camera_profile", None)
    if profile is not None:
        return profile
    zedx = getattr(getattr(robot, "config", None), "zedx", None)
    if zedx is not None:
        view = ZEDX if zedx.crop_to == "none" else camera_profile(zedx.crop_to)
        return replace(view, name="zedx", mount_height_m=zedx.mount_height_m)
    recorded = getattr(robot, "recorded_camera", None)
    return None if recorded is None else CameraProfile(**recorded)


def build_policy(name: str | None, robot, seed: int = 0, temperature: float = 0.0,
                 predicted_masks: bool = False) -> NavPolicy:
    """``random`` (any backend), ``expert`` or ``shortest-path`` (sim teachers), or a policy directory
    (acting greedily at ``temperature`` 0, else drawing from softmax(logits / temperature), seeded by ``seed``;
    on a segmenter's masks, ``predicted_masks``, without its arrival STOP; its points placed for the robot's camera,
    ``policy_camera``)."""
    from ovnav.nav.teachers import TEACHERS

    name = name or DEFAULT_POLICY
    if name == "random":
        return RandomPolicy(seed)
    if name in TEACHERS:
        return ExpertPolicy(robot, name, seed)
    return CheckpointPolicy(resolve_policy_path(name), temperature=temperature, seed=seed,
                            predicted_masks=predicted_masks, camera=policy_camera(robot))

