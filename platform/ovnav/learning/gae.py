"""Generalised advantage estimation over a (T, N) rollout with episode ends inside it."""

import torch


def compute_gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    dones: torch.Tensor,
    last_value: torch.Tensor,
    gamma: float = 0.99,
    gae_lambda: float = 0.95,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Advantages and returns, both (T, N).

    ``rewards[t]``, ``dones[t]``: the reward of the action at step t and whether the episode ended
    with it; ``values[t]`` V(s_t) from the rollout; ``last_value`` (N,) V(s_T), bootstrapping the
    steps after the last one. An ended episode never bootstraps from the next episode's value.
    """
    steps = rewards.shape[0]
    advantages = torch.zeros_like(rewards)
    running = torch.zeros_like(last_value)
    next_value = last_value
    for t in reversed(range(steps)):
        not_done = 1.0 - dones[t].to(rewards.dtype)
        delta = rewards[t] + gamma * next_value * not_done - values[t]
        running = delta + gamma * gae_lambda * not_done * running
        advantages[t] = running
        next_value = values[t]
    return advantages, advantages + values


def discounted_returns(
    rewards: torch.Tensor, dones: torch.Tensor, last_value: torch.Tensor, gamma: float = 0.99
) -> torch.Tensor:
    """Bootstrapped discounted returns (T, N), the ``use_gae=False`` target."""
    returns = torch.zeros_like(rewards)
    running = last_value
    for t in reversed(range(rewards.shape[0])):
        running = rewards[t] + gamma * running * (1.0 - dones[t].to(rewards.dtype))
        returns[t] = running
    return returns
