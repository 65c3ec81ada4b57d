"""A trained checkpoint as a single-environment navigation policy: observation dict -> action.

Observation (the env's contract): ``rgb`` (H, W, 3) uint8, ``goal_mask`` (H, W) uint8 0/1,
``goal_embedding`` (Dt,) float32 from the policy's text encoder, ``prev_action`` int token, and for a
policy that takes the bump (``PolicyConfig.bump_input``) ``bumped`` 0/1, and for one that takes the goal depth
(``PolicyConfig.goal_depth_input``) ``depth_m`` (H, W) float32 metres, registered to ``goal_mask`` (also for one that
takes the free space, ``PolicyConfig.free_space_input``), and for one that takes the visit code
(``PolicyConfig.visit_input``) or the pose (``PolicyConfig.pose_input``) the odometry pose ``odom.x_m``, ``odom.y_m``,
``odom.yaw_rad`` (the navigator keeps the episode's positions, ``ovnav.nav.visits``, and its first pose, the origin
of the start frame, ``ovnav.nav.episode_pose``). A policy that takes the turn code (``PolicyConfig.turn_input``)
needs nothing more: the navigator counts it from ``prev_action`` and ``bumped``
(``ovnav.nav.turns``), as the env does. A policy with the arrival STOP (``PolicyConfig.arrival_stop_m``) needs
``depth_m`` and the odometry pose: the navigator remembers where it has seen the goal (``ovnav.policy.goal_memory``)
and STOPs once the robot is that close to it, whatever the network chose; on a segmenter's masks
(``predicted_masks``) the rule is off. A policy with the depth explorer (``PolicyConfig.explore_until_seen``) needs
``depth_m`` and the odometry pose too: until the goal memory holds a point, the explorer's move
(``ovnav.policy.depth_explorer``) replaces the network's, and with ``PolicyConfig.approach_seen_goal`` its approach
to the points where the goal was seen does after that (unless the network STOPs).
The frame goes through the frozen image encoder, the mask is squashed to ``mask_px`` by
``squash_mask`` and the step runs on the window cache (``PolicyRunner``).
"""

import math
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.nn import functional as F

from ovnav.errors import UserError
from ovnav.nav.episode_pose import EpisodePose
from ovnav.nav.turns import TurnCount
from ovnav.nav.visits import VisitMemory
from ovnav.policy.depth_explorer import DepthExplorer
from ovnav.policy.free_space import free_space_m
from ovnav.policy.goal_depth import goal_depth_m
from ovnav.policy.goal_memory import GoalMemory
from ovnav.policy.inference import PolicyRunner
from ovnav.sim.camera import CameraProfile

ODOMETRY_KEYS = ("odom.x_m", "odom.y_m", "odom.yaw_rad")
"""The pose a policy with the visit or the pose input reads (``ovnav.hal.contract.ODOMETRY_FEATURES``)."""


def squash_mask(mask: np.ndarray | torch.Tensor, size_px: int) -> torch.Tensor:
    """(N, H, W) or (H, W) 0/1 masks -> (N, size, size) uint8, aspect not kept; a cell is 1 when any
    pixel it covers is 1 (max pooling), so small distant goals survive the downscale."""
    m = torch.as_tensor(np.asarray(mask)).to(torch.float32)
    if m.ndim == 2:
        m = m[None]
    if m.shape[-2:] != (size_px, size_px):
        m = F.adaptive_max_pool2d(m[:, None], (size_px, size_px))[:, 0]
    return (m > 0).to(torch.uint8)


def choose_action(logits: torch.Tensor, temperature: float, generator: torch.Generator) -> int:
    """(A,) logits -> an action index: the argmax at temperature 0, else a draw from softmax(logits / T)."""
    if temperature == 0:
        return int(torch.argmax(logits))
    return int(torch.multinomial(torch.softmax(logits / temperature, dim=-1), 1, generator=generator))


class NavigationPolicy:
    """Greedy (``temperature`` 0) or seeded sampled actions of a checkpoint for one environment."""

    def __init__(self, path: str | Path, image_weights: str | Path | None = None, temperature: float = 0.0,
                 seed: int = 0, device: str = "cpu", predicted_masks: bool = False,
                 camera: CameraProfile | None = None) -> None:
        from ovnav.policy.checkpoint import load_checkpoint
        from ovnav.policy.image_encoder import build_image_encoder

        checkpoint = load_checkpoint(path, device)
        self.config, self.metadata = checkpoint.config, checkpoint.metadata
        self.arrival_stop_m = None if predicted_masks else self.config.arrival_stop_m
        """The arrival STOP in force: the config's on the simulator's goal masks, off on a segmenter's
        (``predicted_masks``): there a confident false positive plants a goal point and the rule STOPs beside the
        wrong object (``ovnav.policy.goal_memory``)."""
        self.encoder = build_image_encoder(self.config.image_encoder, image_weights, self.config.image_px,
                                           self.config.image_regions)
        self.runner = PolicyRunner(checkpoint.model, n_envs=1, device=device)
        if temperature < 0:
            raise UserError(f"temperature {temperature}: give 0 (greedy) or a positive temperature")
        self.temperature = temperature
        self._generator = torch.Generator().manual_seed(seed)
        self._visit_memory = VisitMemory()
        self._turn_count = TurnCount()
        self._episode_pose = EpisodePose()
        self.approach_seen_goal = self.config.approach_seen_goal and not predicted_masks
        """The approach in force (``PolicyConfig.approach_seen_goal``): off on a segmenter's masks."""
        mapping = self.config.explore_until_seen or self.approach_seen_goal
        if camera is not None and camera.pitch_deg != 0 and (self.arrival_stop_m is not None or mapping):
            raise UserError(f"camera {camera.name!r} is pitched {camera.pitch_deg:g} deg, but the arrival STOP and the "
                            "depth explorer place depth pixels for a level camera; use a level camera profile")
        hfov_deg = self.config.arrival_hfov_deg if camera is None else camera.hfov_deg
        self._goal_memory = GoalMemory(hfov_deg)
        self._explorer = None
        """The depth explorer (``PolicyConfig.explore_until_seen``). Goal and map points are placed for ``camera``,
        the one whose frames the policy gets (its field of view and mount height), or by default for the config's
        ``arrival_hfov_deg`` and ``camera_height_m``."""
        if mapping:
            height_m = self.config.camera_height_m if camera is None else camera.mount_height_m
            self._explorer = DepthExplorer(hfov_deg, height_m)

    @property
    def explorer_camera_height_m(self) -> float | None:
        """The camera height the depth explorer places its points for; None when the explorer is off."""
        return None if self._explorer is None else self._explorer.camera_height_m

    def reset(self, seed: int | None = None) -> None:
        """Start a new episode (clears the step cache); with ``seed``, its sampled actions are drawn from it,
        so an episode's draws do not depend on the episodes run before it."""
        self.runner.reset()
        self._visit_memory.reset()
        self._turn_count.reset()
        self._episode_pose.reset()
        self._goal_memory.reset()
        if self._explorer is not None:
            self._explorer.reset()
        if seed is not None:
            self._generator.manual_seed(seed)

    def decide(self, obs: dict[str, Any]) -> tuple[int, np.ndarray, float]:
        """One step: (action index, the policy's action probabilities (A,) at temperature 1, value estimate); the
        action is the depth explorer's while it drives (``PolicyConfig.explore_until_seen``, ``approach_seen_goal``)
        and STOP (0) whenever the arrival STOP fires (``arrival_stop_m``); the probabilities stay the network's."""
        text = np.asarray(obs["goal_embedding"], dtype=np.float32)
        if text.shape != (self.config.text_dim,):
            raise UserError(f"goal_embedding has shape {text.shape}, but this policy was trained with the "
                            f"'{self.config.text_encoder}' text encoder ({self.config.text_dim}-d); "
                            f"set the env's text encoder to '{self.config.text_encoder}'")
        features = self.encoder.features(np.asarray(obs["rgb"])[None])
        mask = squash_mask(obs["goal_mask"], self.config.mask_px)
        if self.config.bump_input and "bumped" not in obs:
            raise UserError("this policy takes the bump input, but the observation has no 'bumped' key; give "
                            "obs['bumped'] = 1 when the previous action was a blocked forward move, else 0")
        prev_action, bumped = int(obs["prev_action"]), int(obs.get("bumped", 0))
        prev = torch.tensor([self.config.step_token(prev_action, bumped, self._visits(obs),
                                                    self._turn_count.observe(prev_action, bumped))])
        depth = free = None
        arrival = self.arrival_stop_m is not None
        explore = self._explorer is not None
        if (self.config.goal_depth_input or self.config.free_space_input or arrival or explore) \
                and obs.get("depth_m") is None:
            raise UserError("this policy takes the depth image, but the observation has no 'depth_m'; give the "
                            "depth image in metres at the goal mask's size (on the robot: depth = true under [zedx])")
        if self.config.goal_depth_input:
            depth = torch.from_numpy(goal_depth_m(obs["depth_m"], obs["goal_mask"]))
        if self.config.free_space_input:
            free = torch.from_numpy(free_space_m(obs["depth_m"]))
        pose = None
        if self.config.pose_input:
            pose = torch.from_numpy(self._episode_pose.observe(*self._odometry(obs, "pose")))[None]
        logits, values = self.runner.act(features, torch.from_numpy(text)[None], prev, mask, goal_depth_m=depth,
                                         free_space_m=free, pose=pose)
        action = choose_action(logits[0], self.temperature, self._generator)
        if arrival or explore:
            odom = self._odometry(obs, "arrival STOP" if arrival else "depth explorer")
            seen_m = self._goal_memory.observe(obs["depth_m"], obs["goal_mask"], *odom)
            seen = math.isfinite(seen_m)
            searching = not seen and self.config.explore_until_seen
            approaching = seen and self.approach_seen_goal and action != 0
            if explore and (not seen or approaching):
                self._explorer.observe(obs["depth_m"], *odom, bumped=bool(bumped))
            move = None
            if searching:
                move = self._explorer.action(*odom)
            elif approaching:
                move = self._explorer.approach(self._goal_memory.points_m, *odom)
            if move is not None:
                action = move
            if arrival and seen_m <= self.arrival_stop_m:
                action = 0
        return action, torch.softmax(logits[0], dim=-1).numpy(), float(values[0])

    def _visits(self, obs: dict[str, Any]) -> int:
        """The step's visit code from the observation's odometry (0 for a policy without the visit input)."""
        if not self.config.visit_input:
            return 0
        return self._visit_memory.observe(*self._odometry(obs, "visit"))

    @staticmethod
    def _odometry(obs: dict[str, Any], what: str) -> tuple[float, float, float]:
        """The observation's odometry pose (x_m, y_m, yaw_rad), which the policy's ``what`` input needs."""
        missing = [k for k in ODOMETRY_KEYS if obs.get(k) is None]
        if missing:
            raise UserError(f"this policy takes the {what} input, but the observation has no {', '.join(missing)}; "
                            "give the odometry pose (metres, radians) as the robot backends and the simulator do")
        x, y, yaw = (float(obs[k]) for k in ODOMETRY_KEYS)
        return x, y, yaw

    def act(self, obs: dict[str, Any], env: Any = None) -> int:
        """The action index for ``obs`` (``env`` is accepted for the evaluator's interface and unused)."""
        return self.decide(obs)[0]
