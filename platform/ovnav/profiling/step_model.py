"""The policy step of a deployed robot, split into its timed components.

A step takes the camera frame and the goal and returns an action: segmenter (goal mask from the
frame; GT masks come from the simulator's category ids), frozen image encoder, goal-mask encoder,
token fusion, transformer with its cache, actor and critic heads. ``StepModel`` holds one
environment's state so each component can be called alone (for the breakdown) or all together
(for the whole step), on the same inputs.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ovnav.errors import UserError
from ovnav.policy.free_space import free_space_features, free_space_m
from ovnav.policy.goal_depth import goal_depth_features, goal_depth_m
from ovnav.policy.inference import CACHE_MODES
from ovnav.policy.image_encoder import FrozenImageEncoder, build_image_encoder, encoder_spec
from ovnav.policy.model import OVSegDT, build_policy
from ovnav.policy.pose_input import pose_features
from ovnav.scenes.vocabulary import by_key, category_id

SEGMENTATION_SOURCES = ("gt", "yoloe", "embedded")
DTYPES = {"fp32": torch.float32, "fp16": torch.float16, "bf16": torch.bfloat16}


@dataclass
class StepInputs:
    """One observation at the camera's resolution."""

    rgb: np.ndarray
    """(H, W, 3) uint8."""
    category_ids: np.ndarray
    """(H, W) int32 simulator category ids (what the GT segmenter reads)."""
    goal_text: str
    text_embedding: torch.Tensor
    """(1, Dt) float32."""
    depth_m: np.ndarray | None = None
    """(H, W) float32 metres (what a policy with the goal-depth input reads under the goal mask)."""
    pose: np.ndarray = field(default_factory=lambda: np.zeros(3, np.float32))
    """(3,) float32 [forward_m, left_m, heading_rad] in the episode's start frame (what a policy with the pose input
    reads; ``ovnav.nav.episode_pose``); the start by default."""


def load_policy(policy: str) -> tuple[OVSegDT, str]:
    """A preset name (random weights: latency does not depend on them), a checkpoint directory, or the name of
    a shipped policy under ``policies/`` (``ovsegdt``)."""
    from ovnav.policy.config import PRESETS

    if policy in PRESETS and not Path(policy).exists():
        return build_policy(policy).eval(), f"preset {policy} (random weights)"
    from ovnav.paths import resolve_policy_path
    from ovnav.policy.checkpoint import load_checkpoint

    try:
        path = resolve_policy_path(policy)
    except UserError as err:
        raise UserError(f"{err}; or give a preset: {', '.join(PRESETS)}") from err
    return load_checkpoint(path).model, f"checkpoint {path}"


def load_image_encoder(name: str, weights: str | None, input_px: int | None = None,
                       regions: bool = False) -> tuple[FrozenImageEncoder, str]:
    """The policy's frozen image encoder (with region features for a policy with ``image_regions``); SigLIP
    without local weights is built with random weights (same architecture and cost), and the report says so."""
    try:
        return build_image_encoder(name, weights, input_px, regions), "pretrained"
    except UserError:
        if name != "siglip-b16-256" or weights is not None:
            raise
    from ovnav.policy.siglip_vit import SiglipVisionTower, ViTConfig

    spec = encoder_spec(name)
    return FrozenImageEncoder(spec, SiglipVisionTower(ViTConfig()), lambda x: x / 127.5 - 1.0), "random (no local weights)"


@dataclass
class StepModel:
    """Every component of one robot's policy step, with that robot's cache."""

    policy: OVSegDT
    encoder: FrozenImageEncoder
    seg: str
    segmenter: object | None
    device: str
    dtype: torch.dtype
    cache_mode: str = "window"
    """``window`` (the deployed default: token ring buffer, exact) or ``kv`` (per-layer KV cache)."""
    cache: list = field(default_factory=list)
    step_index: int = 0

    def __post_init__(self) -> None:
        if self.seg not in SEGMENTATION_SOURCES:
            raise UserError(f"unknown segmentation source {self.seg!r}; choose one of: {', '.join(SEGMENTATION_SOURCES)}")
        self.policy = self.policy.to(self.device).eval()
        self.encoder.network.to(self.device)
        if self.cache_mode not in CACHE_MODES:
            raise UserError(f"unknown cache mode {self.cache_mode!r}; choose one of: {', '.join(CACHE_MODES)}")
        self._empty_cache()

    def _empty_cache(self) -> None:
        empty = self.policy.empty_window if self.cache_mode == "window" else self.policy.empty_kv_cache
        self.cache = list(empty(1, self.device))

    def _autocast(self):
        kind = "cuda" if self.device.startswith("cuda") else "cpu"
        return torch.autocast(kind, dtype=self.dtype, enabled=self.dtype != torch.float32)

    def goal_mask(self, x: StepInputs) -> np.ndarray:
        """(H, W) bool goal mask: the simulator's (gt) or a segmenter's prediction."""
        if self.seg == "gt":
            category = by_key(x.goal_text)
            return x.category_ids == category_id(category)
        return self.segmenter.segment(x.rgb, x.goal_text).mask

    def mask_tensor(self, mask: np.ndarray) -> torch.Tensor:
        """(H, W) bool -> (1, 224, 224) float on the device (nearest resize, like the env)."""
        t = torch.from_numpy(mask.astype(np.float32))[None, None].to(self.device)
        size = self.policy.cfg.mask_px
        return torch.nn.functional.interpolate(t, size=(size, size), mode="nearest")[:, 0]

    def goal_depth(self, x: StepInputs, mask: np.ndarray) -> torch.Tensor | None:
        """(1,) goal distance in metres under the (H, W) goal mask, or None for a policy without that input."""
        if not self.policy.cfg.goal_depth_input:
            return None
        if x.depth_m is None:
            raise UserError("this policy takes the goal depth; give StepInputs.depth_m")
        return torch.from_numpy(goal_depth_m(x.depth_m, mask)).to(self.device)

    def free_space(self, x: StepInputs) -> torch.Tensor | None:
        """(1, 2, COLUMNS) free distances in metres from the depth, or None for a policy without that input."""
        if not self.policy.cfg.free_space_input:
            return None
        if x.depth_m is None:
            raise UserError("this policy takes the free space; give StepInputs.depth_m")
        return torch.from_numpy(free_space_m(x.depth_m)).to(self.device)

    def pose(self, x: StepInputs) -> torch.Tensor | None:
        """(1, 3) start-frame pose, or None for a policy without that input."""
        if not self.policy.cfg.pose_input:
            return None
        return torch.as_tensor(x.pose, dtype=torch.float32, device=self.device)[None]

    @torch.no_grad()
    def image_features(self, x: StepInputs) -> torch.Tensor:
        with self._autocast():
            return self.encoder.features(torch.from_numpy(x.rgb[None]).to(self.device)).float()

    @torch.no_grad()
    def mask_feature(self, mask: torch.Tensor) -> torch.Tensor:
        with self._autocast():
            return self.policy.goal_mask_encoder(mask)

    @torch.no_grad()
    def token(self, features: torch.Tensor, text: torch.Tensor, mask_feature: torch.Tensor,
              goal_depth: torch.Tensor | None = None, free_space: torch.Tensor | None = None,
              pose: torch.Tensor | None = None) -> torch.Tensor:
        """The fused step token (1, C); ``goal_depth`` from ``goal_depth``, ``free_space`` from ``free_space`` and
        ``pose`` from ``pose`` for a policy with those inputs."""
        p = self.policy
        prev = torch.zeros(1, dtype=torch.long, device=self.device)
        di = p.cfg.image_dim
        with self._autocast():
            token = p.fusion(torch.cat([features[:, :di], text, p.prev_action_embedding(prev), mask_feature.float()],
                                       dim=-1))
            if p.goal_depth_embedding is not None:
                token = token + p.goal_depth_embedding(goal_depth_features(goal_depth))
            if p.image_region_embedding is not None:
                token = token + p.image_region_embedding(features[:, di:])
            if p.free_space_embedding is not None:
                token = token + p.free_space_embedding(free_space_features(free_space))
            if p.pose_embedding is not None:
                token = token + p.pose_embedding(pose_features(pose))
            return token

    @torch.no_grad()
    def transformer(self, token: torch.Tensor) -> torch.Tensor:
        """One transformer step against this robot's cache; returns the action logits (1, A).

        ``kv``: one query per layer against the KV cache, then the heads. ``window``: the step graph
        over the token window (``OVSegDT.step_token``), whose last layer computes only the new query;
        the heads are fused into it. A full window costs as much as a sliding one, so timings do not
        depend on the step index."""
        positions = torch.tensor([self.step_index], device=self.device)
        with self._autocast():
            if self.cache_mode == "window":
                logits, _, *self.cache = self.policy.step_token(token, positions, *self.cache)
                return logits
            hidden, *self.cache = self.policy.transformer.step(token, positions, *self.cache)
            return self.policy.action_logits(hidden)

    @torch.no_grad()
    def heads(self, hidden: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        with self._autocast():
            return self.policy.action_logits(hidden), self.policy.critic(hidden)

    def step(self, x: StepInputs) -> int:
        """The whole step: frame and goal in, action out."""
        goal_mask = self.goal_mask(x)
        mask = self.mask_tensor(goal_mask)
        features = self.image_features(x)
        token = self.token(features, x.text_embedding.to(self.device), self.mask_feature(mask),
                           self.goal_depth(x, goal_mask), self.free_space(x), self.pose(x))
        logits = self.transformer(token)
        self.step_index += 1
        if self.step_index == self.policy.cfg.max_positions:
            self.step_index = 0
            self._empty_cache()
        return int(logits.argmax(-1)[0])
