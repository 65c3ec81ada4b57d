"""Batched, cached inference over N environments with a sliding window of ``context`` (100) steps.

``PolicyRunner`` keeps, per environment, a ring buffer of the last ``context`` steps and the step
index of the next step, which is its position id (the true step index in the episode). ``act``
takes one observation per environment; ``done`` (N,) marks environments that start a new episode
at this step, so their cache and step index are cleared first.

Two cache modes (``CACHE_MODES``):

- ``window`` (default): caches each step's fused token (so the mask encoder and fusion run once
  per step, not once per step per window position) and runs the transformer over the window. It is
  *exactly* the chunk forward over the last ``context`` steps with their true position ids, i.e.
  what the policy was trained on (chunks of at most ``context`` steps, random position offsets).
  A per-layer KV cache rides along and answers while an episode is younger than ``context``
  steps, where it equals the window (``OVSegDT.step_exact_fast``), so the window pass is paid only
  after it slides.
- ``kv``: a per-layer key/value cache (one query per layer per step): faster, equal to ``window``
  for an episode's first ``context`` steps, an approximation after the window slides (deep-layer
  keys keep history from before the window). ``platform bench policy`` measures both.

``window_logits`` is the reference: it recomputes the whole window from the raw step inputs.
"""

import torch

from ovnav.errors import UserError
from ovnav.policy.model import OVSegDT

CACHE_MODES = ("window", "kv")


class PolicyRunner:
    """Stateful wrapper of ``OVSegDT.step`` / ``step_kv`` for N environments (eval mode, no gradients)."""

    def __init__(self, model: OVSegDT, n_envs: int, device: torch.device | str = "cpu", mode: str = "window") -> None:
        if mode not in CACHE_MODES:
            raise UserError(f"unknown cache mode '{mode}'; choose one of: {', '.join(CACHE_MODES)}")
        self.model = model.eval()
        self.n_envs, self.mode = n_envs, mode
        self.device = torch.device(device)
        if mode == "window":
            self.cache = [*model.empty_window(n_envs, self.device), *model.empty_kv_cache(n_envs, self.device)]
            self._valid_slots = (2, 5)  # the window's and the KV cache's valid (N, W) masks
        else:
            self.cache = list(model.empty_kv_cache(n_envs, self.device))
            self._valid_slots = (2,)
        self.step_index = torch.zeros(n_envs, dtype=torch.long, device=self.device)

    def reset(self, env_mask: torch.Tensor | None = None) -> None:
        """Forget the history of the environments where ``env_mask`` (N,) is True (all when None)."""
        if env_mask is None:
            env_mask = torch.ones(self.n_envs, dtype=torch.bool)
        env_mask = torch.as_tensor(env_mask, dtype=torch.bool, device=self.device)
        for i in self._valid_slots:
            self.cache[i] = self.cache[i] & ~env_mask[:, None]
        self.step_index = torch.where(env_mask, torch.zeros_like(self.step_index), self.step_index)

    @torch.no_grad()
    def act(self, image_features: torch.Tensor, text: torch.Tensor, prev_action: torch.Tensor,
            goal_mask: torch.Tensor, done: torch.Tensor | None = None,
            goal_depth_m: torch.Tensor | None = None, free_space_m: torch.Tensor | None = None,
            pose: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """One step for every environment.

        image_features (N, Di) float (from ``FrozenImageEncoder.features``); text (N, Dt) float;
        prev_action (N,) long tokens (0 at an episode's first step); goal_mask (N, 224, 224)
        float/uint8; done (N,) bool: the environment starts a new episode at this step; goal_depth_m (N,)
        float metres, NaN = not seen, for a policy with the goal-depth input, and free_space_m (N, 2, COLUMNS)
        float metres for one with the free-space input, and pose (N, 3) [forward_m, left_m, heading_rad] in the
        episode's start frame for one with the pose input (``OVSegDT.tokens``). Returns logits (N, A) and values
        (N,).
        """
        if done is not None:
            self.reset(done)
        step = self.model.step_exact_fast if self.mode == "window" else self.model.step_kv
        d = self.device
        depth = None if goal_depth_m is None else goal_depth_m.to(d)
        free = None if free_space_m is None else free_space_m.to(d)
        where = None if pose is None else pose.to(d)
        logits, values, *self.cache = step(image_features.to(d), text.to(d), prev_action.to(d), goal_mask.to(d),
                                           self.step_index, *self.cache, goal_depth_m=depth, free_space_m=free,
                                           pose=where)
        self.step_index = self.step_index + 1
        return logits, values


@torch.no_grad()
def window_logits(model: OVSegDT, image_features: torch.Tensor, text: torch.Tensor, prev_action: torch.Tensor,
                  goal_mask: torch.Tensor, step: int,
                  goal_depth_m: torch.Tensor | None = None, free_space_m: torch.Tensor | None = None,
                  pose: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """The reference for step ``step`` of an episode: recompute the last ``context`` steps at once.

    Arguments hold the episode so far for N environments: image_features (N, T, Di), text (N, Dt),
    prev_action (N, T), goal_mask (N, T, 224, 224), goal_depth_m (N, T) with the goal-depth input,
    free_space_m (N, T, 2, COLUMNS) with the free-space input, pose (N, T, 3) with the pose input, with T > step.
    Position ids are the true step indices ``max(0, step - context + 1) .. step``. Returns logits (N, A) and values
    (N,) of ``step``.
    """
    start = max(0, step - model.cfg.context + 1)
    n = prev_action.shape[0]
    positions = torch.arange(start, step + 1, device=prev_action.device).expand(n, -1)
    depth = None if goal_depth_m is None else goal_depth_m[:, start:step + 1]
    free = None if free_space_m is None else free_space_m[:, start:step + 1]
    where = None if pose is None else pose[:, start:step + 1]
    out = model(image_features[:, start:step + 1], text, prev_action[:, start:step + 1],
                goal_mask[:, start:step + 1], positions, with_seg=False, goal_depth_m=depth, free_space_m=free,
                pose=where)
    return out.logits[:, -1], out.values[:, -1]
