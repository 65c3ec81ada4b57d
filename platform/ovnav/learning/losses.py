"""The loss terms: clipped PPO surrogate, clipped value loss, DAgger imitation, entropy.

Every function takes flat per-sample tensors (B,) (padding already removed) and returns
per-sample losses so that callers can weight them (EALM per-sample) before averaging.
"""

import torch


def ppo_surrogate(
    new_log_prob: torch.Tensor, old_log_prob: torch.Tensor, advantages: torch.Tensor, clip_param: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-sample clipped surrogate loss -min(r A, clip(r, 1-eps, 1+eps) A) and the ratio r, both (B,)."""
    ratio = torch.exp(new_log_prob - old_log_prob)
    unclipped = ratio * advantages
    clipped = torch.clamp(ratio, 1.0 - clip_param, 1.0 + clip_param) * advantages
    return -torch.min(unclipped, clipped), ratio


def value_loss(
    new_values: torch.Tensor, old_values: torch.Tensor, returns: torch.Tensor, value_clip: float
) -> torch.Tensor:
    """Per-sample 0.5 * max((V - R)^2, (V_clipped - R)^2) with V_clipped = V_old + clip(V - V_old, +-c).

    ``value_clip <= 0`` gives the plain 0.5 * (V - R)^2 (habitat-lab's convention of the 0.5 factor).
    """
    squared = (new_values - returns).pow(2)
    if value_clip <= 0:
        return 0.5 * squared
    clipped = old_values + torch.clamp(new_values - old_values, -value_clip, value_clip)
    return 0.5 * torch.max(squared, (clipped - returns).pow(2))


def dagger_loss(logits: torch.Tensor, teacher_actions: torch.Tensor) -> torch.Tensor:
    """Per-sample -log pi(a_teacher | s) (B,) from logits (B, A) and teacher actions (B,) int."""
    return -torch.log_softmax(logits, dim=-1).gather(-1, teacher_actions.long().unsqueeze(-1)).squeeze(-1)


def entropy(logits: torch.Tensor) -> torch.Tensor:
    """Per-sample categorical entropy in nats (B,)."""
    log_p = torch.log_softmax(logits, dim=-1)
    return -(log_p.exp() * log_p).sum(-1)


def log_prob(logits: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    """log pi(a | s) (B,) of the taken actions."""
    return torch.log_softmax(logits, dim=-1).gather(-1, actions.long().unsqueeze(-1)).squeeze(-1)
