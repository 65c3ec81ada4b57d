"""One training update over a filled rollout: PPO, DAgger and their mixes (see ``mixing``).

Per minibatch: total = value_loss_coef * L_value + action_loss - entropy_coef * H + seg_loss_coef * L_seg
(+ goal_heading_loss_coef * L_goal_heading for a policy with that head), action_loss = mean(w_ppo * L_PPO +
w_dagger * L_DAgger). Advantages are not normalised by default.
L_DAgger of a step the teacher labels STOP is multiplied by ``dagger_stop_weight`` (``label_weight``);
the logged ``loss/dagger`` and ``replay/dagger_loss`` stay the unweighted mean -log pi(a_teacher).
"""

from collections.abc import Callable
from dataclasses import dataclass

import torch

from ovnav.learning import losses
from ovnav.learning.config import TrainConfig
from ovnav.learning.mixing import LossMixer
from ovnav.learning.replay import DaggerReplay
from ovnav.learning.rollout import RolloutStorage
from ovnav.sim.actions import Action


class ChunkForward(torch.nn.Module):
    """Wraps ``agent.forward_chunks`` as a module ``forward`` so that DDP can hook it."""

    def __init__(self, agent):
        super().__init__()
        self.network = agent.network
        self._agent = agent

    def forward(self, inputs, position_ids, valid):
        return self._agent.forward_chunks(inputs, position_ids, valid)


@dataclass(frozen=True)
class UpdateContext:
    env_steps: int
    """env steps (all ranks) done before this update"""
    update: int
    """0-based update index"""
    lr: float
    clip_param: float


AUX_LOSS_COEFS = {"seg": "seg_loss_coef", "goal_heading": "goal_heading_loss_coef"}
"""The policy's auxiliary losses (``TrainablePolicy.forward_chunks``) by name -> the ``TrainConfig`` field weighting
each."""


def auxiliary_loss(config: TrainConfig, aux: dict[str, torch.Tensor]) -> torch.Tensor:
    """The weighted sum of the auxiliary losses ``aux`` (a zero tensor when there are none)."""
    unknown = set(aux) - set(AUX_LOSS_COEFS)
    if unknown:
        raise ValueError(f"no TrainConfig coefficient for the auxiliary losses {sorted(unknown)}")
    return sum((getattr(config, AUX_LOSS_COEFS[name]) * loss for name, loss in aux.items()), torch.zeros(()))


def _identity(x: torch.Tensor) -> torch.Tensor:
    return x


def label_weight(config: TrainConfig, teacher_actions: torch.Tensor) -> torch.Tensor:
    """(B,) imitation weight of each label: ``dagger_stop_weight`` for STOP, else 1."""
    return 1.0 + (config.dagger_stop_weight - 1.0) * (teacher_actions == int(Action.STOP)).float()


def set_learning_rate(optimizer: torch.optim.Optimizer, lr: float) -> None:
    """Each param group's lr = ``lr`` times the group's ``lr_scale`` (1 when absent; ``trainer.param_groups``)."""
    for group in optimizer.param_groups:
        group["lr"] = lr * group.get("lr_scale", 1.0)


def update_policy(
    forward: torch.nn.Module,
    parameters: list[torch.nn.Parameter],
    optimizer: torch.optim.Optimizer,
    storage: RolloutStorage,
    advantages: torch.Tensor,
    returns: torch.Tensor,
    mixer: LossMixer,
    config: TrainConfig,
    context: UpdateContext,
    generator: torch.Generator,
    all_reduce_mean: Callable[[torch.Tensor], torch.Tensor] = _identity,
) -> dict[str, float]:
    """Run ``ppo_epochs`` x ``num_minibatches`` optimiser steps; return the update's mean statistics.

    ``forward`` is ``ChunkForward`` (or its DDP wrapper); ``all_reduce_mean`` averages a tensor over
    ranks (the EALM entropy, so that every rank computes the same lambda).
    """
    set_learning_rate(optimizer, context.lr)
    totals: dict[str, float] = {}
    count = 0
    for _ in range(config.ppo_epochs):
        batches = storage.minibatches(
            config.num_minibatches, advantages, returns, config.context_length, config.max_positions,
            config.shuffle_position_ids, generator,
        )
        for mb in batches:
            logits, values, aux = forward(mb.inputs, mb.position_ids, mb.valid)
            v = mb.valid
            logits, values = logits[v], values[v]
            adv = mb.advantages[v]
            if config.normalize_advantage:
                adv = (adv - adv.mean()) / (adv.std() + 1e-8)
            sample_entropy = losses.entropy(logits)
            mean_entropy = float(all_reduce_mean(sample_entropy.detach().mean()))
            mix = mixer.mix(sample_entropy.detach(), mean_entropy, context.env_steps, context.update)
            new_log_prob = losses.log_prob(logits, mb.actions[v])
            ppo_i, ratio = losses.ppo_surrogate(new_log_prob, mb.old_log_probs[v], adv, context.clip_param)
            ppo_i = ppo_i * ~mb.teacher_driven[v]  # a step the teacher drove was not sampled from the policy
            teacher = mb.teacher_actions[v]
            labelled = teacher >= 0
            dagger_i = losses.dagger_loss(logits, teacher.clamp(min=0)) * labelled
            value_l = losses.value_loss(values, mb.old_values[v], mb.returns[v], config.value_clip).mean()
            if mix.critic_only:  # zero, but still a function of the actor (DDP expects every gradient)
                action_loss = 0.0 * logits.sum()
                entropy_term = torch.zeros(())
            else:
                action_loss = (mix.ppo * ppo_i + mix.dagger * dagger_i * label_weight(config, teacher)).mean()
                entropy_term = sample_entropy.mean()
            total = (
                config.value_loss_coef * value_l + action_loss - config.entropy_coef * entropy_term
                + auxiliary_loss(config, aux)
            )
            optimizer.zero_grad(set_to_none=True)
            total.backward()
            grad_norm = torch.nn.utils.clip_grad_norm_(parameters, config.max_grad_norm)
            optimizer.step()
            stats = {
                "loss/total": float(total.detach()),
                "loss/value": float(value_l.detach()),
                "loss/ppo_actor": float(ppo_i.detach().mean()),
                "loss/dagger": float(dagger_i.detach().sum() / labelled.sum().clamp(min=1)),
                "loss/action": float(action_loss.detach()),
                **{f"loss/{name}": float(loss.detach()) for name, loss in aux.items()},
                "entropy": float(sample_entropy.detach().mean()),
                "lambda": mix.lam,
                "ppo/ratio": float(ratio.detach().mean()),
                "ppo/clip_fraction": float(((ratio.detach() - 1.0).abs() > context.clip_param).float().mean()),
                "grad_norm": float(grad_norm),
                "critic_only": float(mix.critic_only),
            }
            for key, value in stats.items():
                totals[key] = totals.get(key, 0.0) + value
            count += 1
    out = {key: value / count for key, value in totals.items()}
    out["entropy_ema"] = mixer.entropy_ema if mixer.entropy_ema is not None else float("nan")
    out["lr"] = context.lr
    return out


def replay_update(
    forward: torch.nn.Module,
    parameters: list[torch.nn.Parameter],
    optimizer: torch.optim.Optimizer,
    replay: DaggerReplay,
    config: TrainConfig,
    generator: torch.Generator,
) -> dict[str, float]:
    """``dagger_replay_minibatches`` imitation steps on chunks drawn from the aggregated replay, each
    about one on-policy minibatch in size: loss = L_DAgger + the weighted auxiliary losses (``auxiliary_loss``; the
    learning rate is the one ``update_policy`` just set)."""
    target = max(1, config.steps_per_update // config.num_minibatches)
    dagger_sum = 0.0
    aux_sums: dict[str, float] = {}
    for _ in range(config.dagger_replay_minibatches):
        batch = replay.sample(target, config.max_positions, config.shuffle_position_ids, generator)
        logits, values, aux = forward(batch.inputs, batch.position_ids, batch.valid)
        v = batch.valid
        teacher = batch.teacher_actions[v]
        labelled = teacher >= 0
        dagger_i = losses.dagger_loss(logits[v], teacher.clamp(min=0)) * labelled
        n_labelled = labelled.sum().clamp(min=1)
        dagger = dagger_i.sum() / n_labelled
        weighted = (dagger_i * label_weight(config, teacher)).sum() / n_labelled
        total = weighted + auxiliary_loss(config, aux) + 0.0 * values[v].sum()  # DDP expects every gradient
        optimizer.zero_grad(set_to_none=True)
        total.backward()
        torch.nn.utils.clip_grad_norm_(parameters, config.max_grad_norm)
        optimizer.step()
        dagger_sum += float(dagger.detach())
        for name, loss in aux.items():
            aux_sums[name] = aux_sums.get(name, 0.0) + float(loss.detach())
    count = max(1, config.dagger_replay_minibatches)
    return {"replay/dagger_loss": dagger_sum / count,
            **{f"replay/{name}_loss": value / count for name, value in aux_sums.items()},
            "replay/steps": float(replay.num_steps)}


def learning_rate(config: TrainConfig, update: int, num_updates: int) -> float:
    """Linear decay from ``lr`` towards 0 over ``num_updates`` (paper), or constant (authors' code)."""
    if config.lr_schedule == "constant":
        return config.lr
    return config.lr * (1.0 - update / max(1, num_updates))


def clip_param(config: TrainConfig, update: int, num_updates: int) -> float:
    if not config.linear_clip_decay:
        return config.clip_param
    return config.clip_param * (1.0 - update / max(1, num_updates))
