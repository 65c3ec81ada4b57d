"""What drives the loop: a navigation policy that maps an observation to a discrete action.

The kinds: ``random`` (a seeded baseline), ``expert`` (the nav helper's privileged teacher; sim only, it reads the
true pose and the scene's grid) and a checkpoint directory of an OVSegDT policy (``config.json`` +
``model.safetensors``), run with the policy package's ``PolicyRunner`` (the cached window of 100
steps). Every policy gets the navigation observation of ``ovnav.nav.env`` (``rgb``, ``goal_mask``,
``goal_embedding``, ``prev_action``, ``goal_text``) plus the robot's own keys, and returns a
``Decision`` with the action probabilities and value when it has them (recorded in MCAP).
"""

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ovnav.errors import UserError
from ovnav.paths import POLICIES_DIR
from ovnav.sim.actions import Action

DEFAULT_POLICY = "ovsegdt"
"""The shipped policy under ``policies/``."""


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
        from ovnav.nav.generate import compile_scene
        from ovnav.nav.geodesic import DistanceField, GridGraph, cells_of_points, clearance_cost
        from ovnav.nav.teachers import PrivilegedState
        from ovnav.scenes.labels import label_model
        from ovnav.scenes.vocabulary import resolve

        if self._task is None:
            self._task = scene_goals(self.robot.scene, self.robot.camera.name)
        category = resolve(goal_text)
        if category is None or category.name not in self._task.goal_sets:
            present = ", ".join(sorted(self._task.goal_sets)) or "none"
            raise UserError(f"--goal {goal_text!r}: no reachable object of that category in scene "
                            f"{self.robot.scene!r}; objects there: {present}")
        goal_set = self._task.goal_sets[category.name]
        grid, graph = self._task.grid, self._task.graph
        if self._planning_graph is None:
            self._planning_graph = GridGraph(grid.navigable, grid.resolution_m,
                                             clearance_cost(grid.free, grid.resolution_m, grid.robot_radius_m))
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
            hfov_deg=self.robot.camera.hfov_deg, step=0)
        self.teacher.reset(self._state)

    def act(self, obs: dict[str, Any]) -> Decision:
        self._state.pose = tuple(float(v) for v in self.robot.world.pose())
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
    """An OVSegDT policy directory (``config.json``, ``model.safetensors``), greedy on its logits."""

    def __init__(self, path: str | Path, device: str = "cpu", sample: bool = False, seed: int = 0):
        import torch
        from safetensors.torch import load_file

        from ovnav.policy.config import config_from_dict
        from ovnav.policy.image_encoder import build_image_encoder
        from ovnav.policy.inference import PolicyRunner
        from ovnav.policy.model import OVSegDT

        path = Path(path)
        config_file, weights_file = path / "config.json", path / "model.safetensors"
        if not (config_file.is_file() and weights_file.is_file()):
            raise UserError(f"--policy {path}: expected a policy directory with config.json and model.safetensors "
                            "(or --policy expert in sim)")
        self.name = path.name
        self.config = config_from_dict(json.loads(config_file.read_text(encoding="utf-8")), str(config_file))
        self.text_encoder = self.config.text_encoder
        model = OVSegDT(self.config)
        model.load_state_dict(load_file(str(weights_file)))
        self.encoder = build_image_encoder(self.config.image_encoder)
        self.runner = PolicyRunner(model, n_envs=1, device=device)
        self.sample = sample
        self._torch = torch
        self._generator = torch.Generator().manual_seed(seed)

    def reset(self, goal_text: str) -> None:
        self.runner.reset()

    def act(self, obs: dict[str, Any]) -> Decision:
        from ovnav.learning.ovsegdt_agent import resize_mask

        torch = self._torch
        features = self.encoder.features(torch.as_tensor(np.asarray(obs["rgb"]))[None])
        mask = resize_mask(np.asarray(obs["goal_mask"])[None], self.config.mask_px)
        text = torch.as_tensor(np.asarray(obs["goal_embedding"], np.float32))[None]
        prev = torch.tensor([int(obs["prev_action"])])
        logits, values = self.runner.act(features, text, prev, mask)
        probs = torch.softmax(logits[0].float(), dim=-1)
        if self.sample:
            index = int(torch.multinomial(probs, 1, generator=self._generator))
        else:
            index = int(torch.argmax(probs))
        return Decision(Action(index), probs.numpy(), float(values[0]))


def resolve_policy_path(name: str) -> Path:
    """A policy directory from a path or the name of a shipped policy under ``policies/``."""
    path = Path(name)
    if path.is_dir():
        return path
    shipped = POLICIES_DIR / name
    if shipped.is_dir():
        return shipped
    available = sorted(p.name for p in POLICIES_DIR.iterdir() if p.is_dir()) if POLICIES_DIR.is_dir() else []
    raise UserError(f"--policy {name!r}: no such directory and no shipped policy of that name "
                    f"(shipped: {', '.join(available) or 'none'}); use --policy expert in sim")


def build_policy(name: str | None, robot, seed: int = 0) -> NavPolicy:
    """``random`` (any backend), ``expert`` or ``shortest-path`` (sim teachers), or a policy directory."""
    from ovnav.nav.teachers import TEACHERS

    name = name or DEFAULT_POLICY
    if name == "random":
        return RandomPolicy(seed)
    if name in TEACHERS:
        return ExpertPolicy(robot, name, seed)
    return CheckpointPolicy(resolve_policy_path(name), seed=seed)

