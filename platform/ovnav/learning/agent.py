"""What the trainer needs from a policy network (the contract ``ovnav.learning`` trains through).

``TrainablePolicy`` is implemented for OVSegDT by ``ovnav.learning.ovsegdt_agent``; any network
with these methods trains with every algorithm here.
"""

from typing import Protocol

import numpy as np
import torch


class TrainablePolicy(Protocol):
    """A recurrent (transformer) actor-critic acting step by step and trained over chunks."""

    num_actions: int
    network: torch.nn.Module
    """Holds every parameter; the trainable ones are optimised, checkpointed and synchronised."""

    def frame_inputs(self, obs: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
        """Per-step inputs (N, ...) computed once from a batched observation and stored in the
        rollout (frozen-encoder features instead of raw pixels). No grad."""

    def initial_state(self, num_envs: int) -> dict[str, torch.Tensor]:
        """The acting state (e.g. KV caches) of ``num_envs`` fresh episodes, as a dict of tensors."""

    def act(
        self, inputs: dict[str, torch.Tensor], episode_step: torch.Tensor, state: dict[str, torch.Tensor]
    ) -> tuple[torch.Tensor, torch.Tensor, dict[str, torch.Tensor]]:
        """One step for every env: logits (N, A), values (N,) and the new state. ``episode_step``
        (N,) is each env's step index; 0 starts a new episode (its state is cleared). No grad."""

    def forward_chunks(
        self, inputs: dict[str, torch.Tensor], position_ids: torch.Tensor, valid: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, dict[str, torch.Tensor]]:
        """Training forward over padded chunks: inputs (B, L, ...), position ids (B, L) long,
        valid (B, L) bool. Returns logits (B, L, A), values (B, L) and the auxiliary losses by name, each a
        scalar tensor averaged over the valid steps: ``seg`` (segmentation), ``goal_heading`` (``ovsegdt_agent``);
        the update weights each by its ``TrainConfig`` coefficient (``update.AUX_LOSS_COEFS``); none is needed."""
