"""DAgger's aggregated dataset: every teacher-labelled episode chunk the student has visited.

The paper's DAgger trains each rollout once, in its own update. Ross et al.'s DAgger aggregates:
every labelled state ever visited stays in the training set. ``DaggerReplay`` keeps the most recent
``capacity_steps`` labelled steps as episode chunks of cached frame inputs (the same tensors the
rollout stores: frozen image features, squashed masks, goal embedding, previous action), so an
update can add imitation minibatches drawn from all of them at the cost of the training pass only.

Chunks keep their episode order (a chunk never crosses an episode start), and a sampled chunk gets
position ids exactly as a rollout chunk does (``rollout.position_offsets``). The trainer saves each
rank's replay beside every checkpoint (``replay-rank{r}.pt``), so a resumed run keeps its dataset.
"""

from collections import deque
from dataclasses import dataclass

import torch

from ovnav.learning.rollout import RolloutStorage, position_offsets


@dataclass(frozen=True)
class ReplayChunk:
    inputs: dict[str, torch.Tensor]
    """name -> (L, ...) cached frame inputs"""
    teacher_actions: torch.Tensor
    """(L,) teacher labels, -1 where there is none"""
    first_step: int
    """the chunk's first step index in its episode"""

    @property
    def length(self) -> int:
        return int(self.teacher_actions.shape[0])


@dataclass
class ReplayBatch:
    """Padded chunks: (B, L, ...) tensors with ``valid`` (B, L) marking real steps."""

    inputs: dict[str, torch.Tensor]
    position_ids: torch.Tensor
    valid: torch.Tensor
    teacher_actions: torch.Tensor


class DaggerReplay:
    """A FIFO of labelled episode chunks holding at most ``capacity_steps`` steps."""

    def __init__(self, capacity_steps: int):
        if capacity_steps < 1:
            raise ValueError(f"capacity_steps must be >= 1, got {capacity_steps}")
        self.capacity_steps = capacity_steps
        self.chunks: deque[ReplayChunk] = deque()
        self.num_steps = 0

    def add_rollout(self, storage: RolloutStorage, context_length: int) -> int:
        """Copy every chunk of a filled rollout that holds a teacher label; return the steps added."""
        added = 0
        for c in storage.chunks(context_length):
            teacher = storage.teacher_actions[c.start:c.start + c.length, c.env]
            if not bool((teacher >= 0).any()):
                continue
            inputs = {name: x[c.start:c.start + c.length, c.env].clone() for name, x in storage.inputs.items()}
            first = int(storage.episode_step[c.start, c.env])
            self._push(ReplayChunk(inputs, teacher.clone(), first))
            added += c.length
        return added

    def _push(self, chunk: ReplayChunk) -> None:
        self.chunks.append(chunk)
        self.num_steps += chunk.length
        while self.num_steps > self.capacity_steps and len(self.chunks) > 1:
            self.num_steps -= self.chunks.popleft().length

    def state_dict(self) -> dict:
        """Every chunk as tensors and ints (a weights-only ``torch.save`` file can hold it)."""
        return {"chunks": [{"inputs": c.inputs, "teacher_actions": c.teacher_actions, "first_step": c.first_step}
                           for c in self.chunks]}

    def load_state_dict(self, state: dict) -> None:
        """The saved chunks, trimmed to this replay's capacity (which may differ from the saved run's)."""
        self.chunks.clear()
        self.num_steps = 0
        for c in state["chunks"]:
            self._push(ReplayChunk(dict(c["inputs"]), c["teacher_actions"], int(c["first_step"])))

    def sample(self, target_steps: int, max_positions: int, shuffle_position_ids: bool,
               generator: torch.Generator) -> ReplayBatch:
        """Chunks drawn uniformly (without replacement) until they hold at least ``target_steps``
        steps or the buffer is used up."""
        if not self.chunks:
            raise RuntimeError("the replay is empty; add a rollout first")
        order = torch.randperm(len(self.chunks), generator=generator).tolist()
        picked: list[ReplayChunk] = []
        steps = 0
        for i in order:
            picked.append(self.chunks[i])
            steps += picked[-1].length
            if steps >= target_steps:
                break
        return _pad(picked, max_positions, shuffle_position_ids, generator)


def _pad(chunks: list[ReplayChunk], max_positions: int, shuffle: bool, generator: torch.Generator) -> ReplayBatch:
    longest = max(c.length for c in chunks)
    lengths = torch.tensor([c.length for c in chunks])
    steps = torch.arange(longest)
    valid = steps.unsqueeze(0) < lengths.unsqueeze(1)
    first = torch.tensor([c.first_step for c in chunks])
    offsets = position_offsets(lengths, first, max_positions, shuffle, generator)
    position_ids = torch.where(valid, offsets.unsqueeze(1) + steps, 0)

    def stack(parts: list[torch.Tensor], fill: int = 0) -> torch.Tensor:
        out = torch.full((len(parts), longest, *parts[0].shape[1:]), fill, dtype=parts[0].dtype)
        for b, p in enumerate(parts):
            out[b, :p.shape[0]] = p
        return out

    names = chunks[0].inputs.keys()
    return ReplayBatch(
        inputs={name: stack([c.inputs[name] for c in chunks]) for name in names},
        position_ids=position_ids,
        valid=valid,
        teacher_actions=stack([c.teacher_actions for c in chunks], fill=-1),
    )
