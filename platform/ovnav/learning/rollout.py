"""Rollout storage over N envs x T steps and its split into episode chunks for the transformer.

The policy's per-step inputs are stored as whatever tensors the policy caches for a frame (for
OVSegDT: the frozen image features, the downsized goal mask, the goal embedding and the previous
action), so training passes never re-run the frozen encoder and never hold raw RGB.

Chunks: each env's T steps are cut at episode starts (and every ``context_length`` steps), so
attention never crosses an episode boundary. A chunk of length L gets contiguous position ids
from a random offset in [0, max_positions - L] ("shuffle position ids") or, without shuffling,
from its true step index in the episode.
"""

from dataclasses import dataclass

import torch


@dataclass(frozen=True)
class Chunk:
    env: int
    start: int
    length: int


@dataclass
class Minibatch:
    """Padded chunks: every tensor is (B, L, ...) with ``valid`` (B, L) marking real steps."""

    inputs: dict[str, torch.Tensor]
    position_ids: torch.Tensor
    valid: torch.Tensor
    actions: torch.Tensor
    old_log_probs: torch.Tensor
    old_values: torch.Tensor
    advantages: torch.Tensor
    returns: torch.Tensor
    teacher_actions: torch.Tensor
    teacher_driven: torch.Tensor

    @property
    def num_steps(self) -> int:
        return int(self.valid.sum())


class RolloutStorage:
    """Fixed-size (T, N) buffers, filled step by step with ``insert``, reused every update."""

    def __init__(self, num_steps: int, num_envs: int):
        self.num_steps, self.num_envs = num_steps, num_envs
        shape = (num_steps, num_envs)
        self.inputs: dict[str, torch.Tensor] = {}
        self.actions = torch.zeros(shape, dtype=torch.long)
        self.log_probs = torch.zeros(shape)
        self.values = torch.zeros(shape)
        self.rewards = torch.zeros(shape)
        self.dones = torch.zeros(shape, dtype=torch.bool)
        self.teacher_actions = torch.full(shape, -1, dtype=torch.long)
        self.teacher_driven = torch.zeros(shape, dtype=torch.bool)
        self.episode_step = torch.zeros(shape, dtype=torch.long)
        self.last_value = torch.zeros(num_envs)
        self.step = 0

    def insert(
        self,
        inputs: dict[str, torch.Tensor],
        episode_step: torch.Tensor,
        actions: torch.Tensor,
        log_probs: torch.Tensor,
        values: torch.Tensor,
        rewards: torch.Tensor,
        dones: torch.Tensor,
        teacher_actions: torch.Tensor,
        teacher_driven: torch.Tensor | None = None,
    ) -> None:
        """Store step ``self.step``: the inputs the policy acted on (N, ...), the step index of
        each env's episode (N,), the executed actions, their log-probs under the policy and values,
        the rewards and done flags the env returned, the teacher's action for the same state (-1 if
        none) and whether the teacher's action was executed instead of a sample (N,) bool (DAgger's
        beta mixture; such steps are off-policy, so the PPO term skips them)."""
        t = self.step
        if t >= self.num_steps:
            raise RuntimeError("rollout storage is full; call after_update() first")
        for name, value in inputs.items():
            if name not in self.inputs:
                self.inputs[name] = torch.zeros((self.num_steps, *value.shape), dtype=value.dtype)
            self.inputs[name][t].copy_(value)
        self.episode_step[t] = episode_step
        self.actions[t] = actions
        self.log_probs[t] = log_probs
        self.values[t] = values
        self.rewards[t] = rewards
        self.dones[t] = dones
        self.teacher_actions[t] = teacher_actions
        self.teacher_driven[t] = False if teacher_driven is None else teacher_driven
        self.step += 1

    def after_update(self) -> None:
        self.step = 0

    def chunks(self, context_length: int) -> list[Chunk]:
        """Every env's steps cut at episode starts and into pieces of at most ``context_length``."""
        if self.step != self.num_steps:
            raise RuntimeError(f"rollout holds {self.step} of {self.num_steps} steps")
        out = []
        starts = self.episode_step == 0
        for env in range(self.num_envs):
            cuts = [0] + [t for t in range(1, self.num_steps) if bool(starts[t, env])] + [self.num_steps]
            for a, b in zip(cuts, cuts[1:]):
                for s in range(a, b, context_length):
                    out.append(Chunk(env, s, min(context_length, b - s)))
        return out

    def minibatches(
        self,
        num_minibatches: int,
        advantages: torch.Tensor,
        returns: torch.Tensor,
        context_length: int,
        max_positions: int,
        shuffle_position_ids: bool,
        generator: torch.Generator,
    ) -> list[Minibatch]:
        """The chunks shuffled and dealt into ``num_minibatches`` groups of about equal step count."""
        chunks = _at_least(self.chunks(context_length), num_minibatches)
        order = torch.randperm(len(chunks), generator=generator).tolist()
        groups: list[list[Chunk]] = [[] for _ in range(num_minibatches)]
        sizes = [0] * num_minibatches
        for i in order:
            g = min(range(num_minibatches), key=lambda k: sizes[k])
            groups[g].append(chunks[i])
            sizes[g] += chunks[i].length
        return [self._gather(g, advantages, returns, max_positions, shuffle_position_ids, generator) for g in groups]

    def _gather(self, chunks, advantages, returns, max_positions, shuffle, generator) -> Minibatch:
        longest = max(c.length for c in chunks)
        steps = torch.arange(longest)
        t_idx = torch.stack([(c.start + steps).clamp(max=c.start + c.length - 1) for c in chunks])  # (B, L)
        n_idx = torch.tensor([c.env for c in chunks]).unsqueeze(1).expand(-1, longest)  # (B, L)
        lengths = torch.tensor([c.length for c in chunks])
        valid = steps.unsqueeze(0) < lengths.unsqueeze(1)
        first = self.episode_step[t_idx[:, 0], n_idx[:, 0]]
        offsets = position_offsets(lengths, first, max_positions, shuffle, generator)
        position_ids = torch.where(valid, offsets.unsqueeze(1) + steps, 0)

        def pick(x: torch.Tensor) -> torch.Tensor:
            return x[t_idx, n_idx]

        return Minibatch(
            inputs={name: pick(x) for name, x in self.inputs.items()},
            position_ids=position_ids,
            valid=valid,
            actions=pick(self.actions),
            old_log_probs=pick(self.log_probs),
            old_values=pick(self.values),
            advantages=pick(advantages),
            returns=pick(returns),
            teacher_actions=pick(self.teacher_actions),
            teacher_driven=pick(self.teacher_driven),
        )


def position_offsets(lengths: torch.Tensor, first_steps: torch.Tensor, max_positions: int, shuffle: bool,
                     generator: torch.Generator) -> torch.Tensor:
    """(B,) first position id of each chunk: random in [0, max_positions - L] when shuffling, else
    the chunk's first step index in its episode (kept inside the table)."""
    if shuffle:
        high = (max_positions - lengths + 1).clamp(min=1)
        return (torch.rand(len(lengths), generator=generator) * high).long()
    return torch.minimum(first_steps, (max_positions - lengths).clamp(min=0))


def _at_least(chunks: list[Chunk], count: int) -> list[Chunk]:
    """Halve the longest chunk until there are ``count`` (so no minibatch is empty)."""
    chunks = list(chunks)
    while len(chunks) < count:
        longest = max(range(len(chunks)), key=lambda i: chunks[i].length)
        c = chunks.pop(longest)
        if c.length < 2:
            raise ValueError(f"a rollout of {sum(x.length for x in chunks) + 1} steps cannot fill {count} minibatches")
        half = c.length // 2
        chunks += [Chunk(c.env, c.start, half), Chunk(c.env, c.start + half, c.length - half)]
    return chunks
