"""How each algorithm weighs the PPO action loss against the DAgger loss.

The action loss of one minibatch is ``mean(w_ppo * L_PPO + w_dagger * L_DAgger)`` with per-sample or
scalar weights chosen here. ``lam`` (the logged "PPO ratio") is the share of PPO in the mix.

- ``ppo``: w_ppo = 1, w_dagger = 0. ``dagger``: the reverse.
- ``ealm``: lambda = clip((H_high - H) / (H_high - H_low), 0, 1) from the policy entropy H, either
  per sample (the paper) or one per minibatch from an EMA of the minibatch-mean entropy (the
  authors' code, default): the minibatch uses the lambda of the EMA *before* its own entropy is
  folded in, 0 while the EMA has no value yet; then EMA <- H (first) or decay*EMA + (1-decay)*H.
- ``dagger-ppo``: a fixed sum w_ppo * L_PPO + w_dagger * L_DAgger.
- ``early-switch``: lambda rises linearly from 0 to 1 between two env-step counts.
- ``dagrl``: DAgger until a step count, then PPO, after a few critic-only updates.
"""

from dataclasses import dataclass

import torch

from ovnav.learning.config import TrainConfig


@dataclass(frozen=True)
class Mix:
    """Weights of one minibatch. ``ppo``/``dagger`` are floats or (B,) tensors (no grad)."""

    ppo: float | torch.Tensor
    dagger: float | torch.Tensor
    lam: float
    critic_only: bool = False


def ealm_lambda(entropy_nats: torch.Tensor | float, h_low: float = 0.35, h_high: float = 0.75):
    """lambda = clip((H_high - H) / (H_high - H_low), 0, 1), elementwise for tensors."""
    if isinstance(entropy_nats, torch.Tensor):
        return torch.clamp((h_high - entropy_nats) / (h_high - h_low), 0.0, 1.0)
    return min(1.0, max(0.0, (h_high - float(entropy_nats)) / (h_high - h_low)))


def linear_handover(env_steps: int, start_steps: int, end_steps: int) -> float:
    """The EarlySwitcher's PPO share: 0 before ``start_steps``, 1 after ``end_steps``, linear between."""
    return min(1.0, max(0.0, (env_steps - start_steps) / (end_steps - start_steps)))


class LossMixer:
    """Chooses the per-minibatch weights for ``config.algo``; carries the EALM entropy EMA and the
    DagRL switch update (both saved in checkpoints through ``state_dict``)."""

    def __init__(self, config: TrainConfig):
        self.config = config
        self.entropy_ema: float | None = None
        self.dagrl_switch_update: int | None = None

    def mix(self, sample_entropy: torch.Tensor, mean_entropy: float, env_steps: int, update: int) -> Mix:
        """Weights for one minibatch.

        ``sample_entropy`` (B,) detached per-sample entropies; ``mean_entropy`` their mean over every
        rank (so the EMA stays identical across ranks); ``env_steps`` steps done before this update
        (all ranks); ``update`` the 0-based update index.
        """
        cfg = self.config
        if update < cfg.critic_warmup_updates:
            return Mix(0.0, 0.0, 0.0, critic_only=True)
        algo = cfg.algo
        if algo == "ppo":
            return Mix(1.0, 0.0, 1.0)
        if algo == "dagger":
            return Mix(0.0, 1.0, 0.0)
        if algo == "dagger-ppo":
            total = cfg.fixed_sum_ppo_weight + cfg.fixed_sum_dagger_weight
            return Mix(cfg.fixed_sum_ppo_weight, cfg.fixed_sum_dagger_weight, cfg.fixed_sum_ppo_weight / total)
        if algo == "early-switch":
            lam = linear_handover(env_steps, cfg.switch_start_steps, cfg.switch_end_steps)
            return Mix(lam, 1.0 - lam, lam)
        if algo == "dagrl":
            return self._dagrl(env_steps, update)
        return self._ealm(sample_entropy, mean_entropy)

    def _ealm(self, sample_entropy: torch.Tensor, mean_entropy: float) -> Mix:
        cfg = self.config
        if cfg.ealm_lambda_mode == "per-sample":
            lam = ealm_lambda(sample_entropy.detach(), cfg.ealm_h_low, cfg.ealm_h_high)
            self._fold_entropy(mean_entropy)
            return Mix(lam, 1.0 - lam, float(lam.mean()))
        lam = 0.0 if self.entropy_ema is None else ealm_lambda(self.entropy_ema, cfg.ealm_h_low, cfg.ealm_h_high)
        self._fold_entropy(mean_entropy)
        return Mix(lam, 1.0 - lam, lam)

    def _fold_entropy(self, mean_entropy: float) -> None:
        decay = self.config.ealm_ema_decay
        if self.entropy_ema is None:
            self.entropy_ema = float(mean_entropy)
        else:
            self.entropy_ema = decay * self.entropy_ema + (1.0 - decay) * float(mean_entropy)

    def _dagrl(self, env_steps: int, update: int) -> Mix:
        cfg = self.config
        if env_steps < cfg.dagrl_switch_steps:
            return Mix(0.0, 1.0, 0.0)
        if self.dagrl_switch_update is None:
            self.dagrl_switch_update = update
        if update - self.dagrl_switch_update < cfg.dagrl_critic_warmup_updates:
            return Mix(0.0, 0.0, 1.0, critic_only=True)
        return Mix(1.0, 0.0, 1.0)

    def state_dict(self) -> dict:
        return {"entropy_ema": self.entropy_ema, "dagrl_switch_update": self.dagrl_switch_update}

    def load_state_dict(self, state: dict) -> None:
        self.entropy_ema = state["entropy_ema"]
        self.dagrl_switch_update = state["dagrl_switch_update"]
