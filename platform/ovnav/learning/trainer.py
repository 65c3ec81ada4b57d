"""The training loop: collect N envs x T steps, compute GAE, update, log, checkpoint.

Rank-local: envs, rollouts, RNG streams (seed + rank). Shared: the network (DDP averages the
gradients, so parameters stay identical), the EALM entropy (averaged before lambda is computed)
and the episode window (gathered on rank 0). Rank 0 writes logs and checkpoints.

Stopping: SIGINT/SIGTERM set a flag. A single process abandons the rollout in flight and saves
the state of the last finished update (so resuming is exact); distributed ranks agree on the flag
at the end of each update and stop there together.
"""

import copy
import math
import random
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch

from ovnav.errors import UserError
from ovnav.learning import checkpoint as ckpt
from ovnav.learning import distributed as D
from ovnav.learning.config import TrainConfig
from ovnav.learning.gae import compute_gae, discounted_returns
from ovnav.learning.mixing import LossMixer
from ovnav.learning.replay import DaggerReplay
from ovnav.learning.rollout import RolloutStorage
from ovnav.learning.run_log import EpisodeWindow, RunLogger
from ovnav.learning.weight_ema import EMA_POLICY_DIR, WeightEMA
from ovnav.learning.update import (
    ChunkForward,
    UpdateContext,
    clip_param,
    learning_rate,
    replay_update,
    update_policy,
)


class VectorEnv(Protocol):
    """The batched env the trainer drives (``ovnav.learning.envs`` adapts the nav vector env).

    ``reset()`` and ``step()`` return observations as a dict of (N, ...) arrays that includes
    ``teacher_action`` (N,) int: the teacher's label of that state (-1 where there is none).
    ``step`` returns (obs, rewards (N,), dones (N,), infos); a done env has already been reset
    and its ``infos[i]["episode"]`` holds ``success``, ``spl`` and ``collisions`` (absent when the
    episode was cut short without statistics, e.g. a restarted worker: then it is not counted). Optional
    ``get_state()``/``set_state(state)`` make resuming continue the episodes in flight.
    """

    num_envs: int

    def reset(self) -> dict[str, np.ndarray]: ...

    def step(self, actions: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, list[dict]]: ...

    def close(self) -> None: ...


def param_groups(network: torch.nn.Module, lr_scales: dict[str, float]) -> list[dict]:
    """The optimiser's groups: the trainable weights in one group with ``lr_scale`` 1, and for each module name of
    ``lr_scales`` whose scale is not 1 (e.g. ``prev_action_embedding``) that module's weights in a group of their own
    with that ``lr_scale``; ``update.set_learning_rate`` sets each group's lr to the update's lr times its scale."""
    trainable = [(name, p) for name, p in network.named_parameters() if p.requires_grad]
    scaled = [(module, float(scale)) for module, scale in lr_scales.items() if scale != 1.0]
    groups = [{"params": [], "lr_scale": 1.0}] + [{"params": [], "lr_scale": scale} for _, scale in scaled]
    for name, p in trainable:
        index = next((i + 1 for i, (module, _) in enumerate(scaled) if name.startswith(module + ".")), 0)
        groups[index]["params"].append(p)
    return groups[:1] + [g for g in groups[1:] if g["params"]]


class Trainer:
    """Trains ``agent`` (a ``TrainablePolicy``) on ``venv`` with ``config``; see module docstring."""

    def __init__(self, config: TrainConfig, agent, venv: VectorEnv, run_dir: Path, ctx: D.DistContext,
                 resume: bool = False, progress: bool = True, on_update: Callable[[dict], None] | None = None,
                 policy_metadata: dict | None = None):
        self.config, self.agent, self.venv, self.ctx = config.validate(), agent, venv, ctx
        self.run_dir = Path(run_dir)
        self.progress, self.on_update = progress and ctx.is_main, on_update
        self.policy_metadata = dict(policy_metadata or {})
        n, t = venv.num_envs, config.rollout_steps
        self.storage = RolloutStorage(t, n)
        self.params = [p for p in agent.network.parameters() if p.requires_grad]
        lr_scales = {"prev_action_embedding": config.prev_action_lr_scale,
                     "goal_depth_embedding": config.goal_depth_lr_scale,
                     "image_region_embedding": config.image_regions_lr_scale,
                     "free_space_embedding": config.free_space_lr_scale,
                     "pose_embedding": config.pose_lr_scale}
        self.optimizer = torch.optim.Adam(param_groups(agent.network, lr_scales), lr=config.lr, eps=config.adam_eps)
        module = ChunkForward(agent)
        if ctx.enabled:
            ids = [ctx.device.index] if ctx.device.type == "cuda" else None
            module = torch.nn.parallel.DistributedDataParallel(module, device_ids=ids)
        self.forward = module
        self.mixer = LossMixer(config)
        self.window = EpisodeWindow(config.reward_window)
        self.replay = DaggerReplay(config.dagger_replay_steps) if config.dagger_replay_steps > 0 else None
        self.weight_ema = WeightEMA(agent.network, config.weight_ema) if config.weight_ema > 0 else None
        self.generator = torch.Generator().manual_seed(config.seed + ctx.rank)
        self.steps_per_update = ctx.world_size * n * t
        self.num_updates = math.ceil(config.total_steps / self.steps_per_update)
        self.update = 0
        self.env_steps = 0
        self.timings = {"env_s": 0.0, "inference_s": 0.0, "update_s": 0.0}
        self.notes: list[str] = []
        self._stop = False
        self._boundary: dict | None = None
        """This rank's ``_local_state`` at the last update boundary: what a checkpoint holds, so a stop
        inside a rollout saves the state the rollout started from."""
        _seed_all(config.seed + ctx.rank)
        if resume:
            self._resume()
        else:
            self._start_episodes(self.venv.reset())
        resumed_at = (self.update, self.env_steps) if resume else None
        self.logger = RunLogger(self.run_dir, resumed_at) if ctx.is_main else None

    # ---- acting -------------------------------------------------------------------------------------
    def _start_episodes(self, obs: dict[str, np.ndarray]) -> None:
        n = self.venv.num_envs
        self.episode_step = torch.zeros(n, dtype=torch.long)
        self.agent_state = self.agent.initial_state(n)
        self._observe(obs)

    def _observe(self, obs: dict[str, np.ndarray]) -> None:
        """Encode the new observations once and run the acting step on them."""
        t0 = time.perf_counter()
        obs = dict(obs)
        teacher = obs.pop("teacher_action", None)
        n = self.venv.num_envs
        self.pending_teacher = torch.full((n,), -1, dtype=torch.long) if teacher is None else torch.as_tensor(
            np.asarray(teacher), dtype=torch.long)
        with torch.no_grad():
            self.pending_inputs = self.agent.frame_inputs(obs)
            self.pending_logits, self.pending_values, self.agent_state = self.agent.act(
                self.pending_inputs, self.episode_step, self.agent_state)
        self.timings["inference_s"] += time.perf_counter() - t0

    def _collect(self) -> bool:
        """Fill the rollout; False when a stop request abandoned it (single process only)."""
        for _ in range(self.config.rollout_steps):
            dist = torch.distributions.Categorical(logits=self.pending_logits)
            actions = dist.sample()
            beta = self.teacher_drive_prob()
            teacher = self.pending_teacher
            drive = torch.zeros(teacher.shape, dtype=torch.bool)
            if beta > 0.0:  # DAgger's beta mixture: the teacher drives some steps (its label is the action)
                drive = (torch.rand(teacher.shape, generator=self.generator) < beta) & (teacher >= 0)
                actions = torch.where(drive, teacher, actions)
            log_probs = dist.log_prob(actions)
            t0 = time.perf_counter()
            obs, rewards, dones, infos = self.venv.step(actions.numpy())
            self.timings["env_s"] += time.perf_counter() - t0
            dones_t = torch.as_tensor(np.asarray(dones), dtype=torch.bool)
            self.storage.insert(self.pending_inputs, self.episode_step, actions, log_probs, self.pending_values,
                                torch.as_tensor(np.asarray(rewards), dtype=torch.float32), dones_t,
                                teacher, drive)
            for i in np.flatnonzero(np.asarray(dones)):
                ep = infos[i].get("episode")
                if ep is None:  # an episode cut short by the env (e.g. a restarted worker): not counted
                    continue
                self._finished.append((float(ep["success"]), float(ep["spl"]), float(ep["collisions"])))
            self.episode_step = torch.where(dones_t, 0, self.episode_step + 1)
            self._observe(obs)
            if self._agreed_stop():  # every rank steps in lockstep, so all of them leave at this step
                return False
        self.storage.last_value = self.pending_values.clone()
        return True

    def teacher_drive_prob(self) -> float:
        """DAgger's beta at the current env step: ``teacher_drive_prob`` decayed linearly to 0."""
        cfg = self.config
        if cfg.teacher_drive_steps <= 0:
            return cfg.teacher_drive_prob
        return cfg.teacher_drive_prob * max(0.0, 1.0 - self.env_steps / cfg.teacher_drive_steps)

    # ---- the loop -----------------------------------------------------------------------------------
    def train(self) -> dict[str, Any]:
        """Run until ``total_steps`` or a stop request; returns the last logged values."""
        previous = {sig: signal.signal(sig, self._request_stop) for sig in (signal.SIGINT, signal.SIGTERM)}
        bar = _progress_bar(self.num_updates * self.steps_per_update, self.env_steps) if self.progress else None
        last: dict[str, Any] = {}
        try:
            self._boundary = self._local_state()
            while self.update < self.num_updates:
                t_start = time.perf_counter()
                timings_before = dict(self.timings)
                self._finished: list[tuple[float, float, float]] = []
                if not self._collect():
                    break
                stats = self._learn()
                wall_s = time.perf_counter() - t_start
                stats.update({f"time/{k[:-2]}_share": (v - timings_before[k]) / max(wall_s, 1e-9)
                              for k, v in self.timings.items()})
                last = self._after_update(stats, wall_s)
                if bar is not None:
                    bar.update(self.steps_per_update)
                    bar.set_postfix(sr=f"{last['train/success']:.2f}", lam=f"{last['lambda']:.2f}", refresh=False)
                if self._agreed_stop():
                    break
            self._write_checkpoint(final=True)
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            if bar is not None:
                bar.close()
            if self.logger is not None:
                self.logger.close()
        return last

    def _learn(self) -> dict[str, float]:
        t0 = time.perf_counter()
        cfg, s = self.config, self.storage
        if cfg.use_gae:
            advantages, returns = compute_gae(s.rewards, s.values, s.dones, s.last_value, cfg.gamma, cfg.gae_lambda)
        else:
            returns = discounted_returns(s.rewards, s.dones, s.last_value, cfg.gamma)
            advantages = returns - s.values
        context = UpdateContext(env_steps=self.env_steps, update=self.update,
                                lr=learning_rate(cfg, self.update, self.num_updates),
                                clip_param=clip_param(cfg, self.update, self.num_updates))
        self.agent.network.train()
        stats = update_policy(self.forward, self.params, self.optimizer, s, advantages, returns, self.mixer, cfg,
                              context, self.generator, lambda x: D.all_reduce_mean(self.ctx, x))
        if self.replay is not None:
            self.replay.add_rollout(s, cfg.context_length)
            stats.update(replay_update(self.forward, self.params, self.optimizer, self.replay, cfg, self.generator))
        if self.weight_ema is not None:
            self.weight_ema.update(self.agent.network)
        self.agent.network.eval()
        s.after_update()
        self.timings["update_s"] += time.perf_counter() - t0
        return stats

    def _after_update(self, stats: dict[str, float], wall_s: float) -> dict[str, Any]:
        for episodes in D.all_gather_objects(self.ctx, self._finished):
            for e in episodes:
                self.window.add(*e)
        self.update += 1
        self.env_steps += self.steps_per_update
        values = {**self.window.summary(), **stats, "steps_per_s": self.steps_per_update / max(wall_s, 1e-9),
                  "teacher_drive_prob": self.teacher_drive_prob(),
                  "ealm_mode": float(self.config.ealm_lambda_mode == "ema")}
        if self.logger is not None:
            self.logger.log(self.update, self.env_steps, values)
        if self.on_update is not None and self.ctx.is_main:
            self.on_update({"update": self.update, "env_steps": self.env_steps, **values})
        self._boundary = self._local_state()
        if self.update % self.config.checkpoint_every == 0:
            self._write_checkpoint()
        return values

    def _agreed_stop(self) -> bool:
        flag = torch.tensor(float(self._stop))
        return bool(D.all_reduce_mean(self.ctx, flag) > 0)

    def _request_stop(self, signum, frame) -> None:
        if self._stop:  # a second request: leave now, the last checkpoint stays valid
            raise KeyboardInterrupt
        self._stop = True
        if self.ctx.is_main:
            sys.stderr.write(f"\n{signal.Signals(signum).name}: saving a checkpoint and stopping\n")

    # ---- checkpoints --------------------------------------------------------------------------------
    def _local_state(self) -> dict:
        """This rank's state at an update boundary (cloned, so later steps do not change it)."""
        get_state = getattr(self.venv, "get_state", None)
        return copy.deepcopy(ckpt.to_safe({
            "rng": ckpt.rng_state(self.generator),
            "episode_step": self.episode_step,
            "agent_state": self.agent_state,
            "pending": {"inputs": self.pending_inputs, "logits": self.pending_logits,
                        "values": self.pending_values, "teacher": self.pending_teacher},
            "env_state": get_state() if get_state is not None else None,
        }))

    def _checkpoint_payload(self, local_states) -> dict:
        ranks = local_states if isinstance(local_states, list) else [local_states]
        return {
            "format": 1,
            "network": copy.deepcopy(self.agent.network.state_dict()),
            "optimizer": copy.deepcopy(self.optimizer.state_dict()),
            "mixer": self.mixer.state_dict(),
            "window": self.window.state_dict(),
            "counters": {"update": self.update, "env_steps": self.env_steps, "world_size": self.ctx.world_size},
            "ranks": ranks,
            "weight_ema": None if self.weight_ema is None else self.weight_ema.state_dict(),
        }

    def _replay_path(self) -> Path:
        return self.run_dir / f"replay-rank{self.ctx.rank}.pt"

    def _write_checkpoint(self, final: bool = False) -> None:
        if self.replay is not None:  # first, so that a kill in between leaves a checkpoint older than it
            ckpt.write_atomic({"update": self.update, "replay": self.replay.state_dict()}, self._replay_path())
            D.barrier(self.ctx)
        local = D.all_gather_objects(self.ctx, self._boundary) if self.ctx.enabled else self._boundary
        payload = self._checkpoint_payload(local)
        if self.ctx.is_main:
            ckpt.write_atomic(payload, self.run_dir / ckpt.CHECKPOINT_NAME)
            if final and hasattr(self.agent, "save_policy"):
                metadata = {**self.policy_metadata, "env_steps": payload["counters"]["env_steps"],
                            "algorithm": self.config.algo, "updates": payload["counters"]["update"]}
                self.agent.save_policy(self.run_dir / "policy", metadata)
                if self.weight_ema is not None:
                    self.agent.save_policy(self.run_dir / EMA_POLICY_DIR,
                                           {**metadata, "weight_ema": self.weight_ema.decay},
                                           network=self.weight_ema.averaged(self.agent.network))
        D.barrier(self.ctx)

    def _resume(self) -> None:
        payload = ckpt.read_checkpoint(self.run_dir / ckpt.CHECKPOINT_NAME)
        if self.replay is not None:
            self._resume_replay(int(payload["counters"]["update"]))
        self.agent.network.load_state_dict(payload["network"])
        self.optimizer.load_state_dict(payload["optimizer"])
        self.mixer.load_state_dict(payload["mixer"])
        if self.weight_ema is not None:
            if payload.get("weight_ema") is None:
                raise UserError(f"{self.run_dir / ckpt.CHECKPOINT_NAME} has no weight average to continue; "
                                "resume without --weight-ema, or start a new run")
            self.weight_ema.load_state_dict(payload["weight_ema"])
        self.window.load_state_dict(payload["window"])
        counters = payload["counters"]
        self.update, self.env_steps = int(counters["update"]), int(counters["env_steps"])
        ranks = payload["ranks"]
        if len(ranks) != self.ctx.world_size:
            self.notes.append(f"resume: checkpoint has {len(ranks)} ranks, run has {self.ctx.world_size}: "
                              "environments restarted, RNG reseeded")
            _seed_all(self.config.seed + self.ctx.rank + 7919 * self.update)
            self._start_episodes(self.venv.reset())
            return
        local = ckpt.from_safe(ranks[self.ctx.rank])
        set_state = getattr(self.venv, "set_state", None)
        if local["env_state"] is not None and set_state is not None:
            set_state(local["env_state"])
            self.episode_step = local["episode_step"]
            self.agent_state = local["agent_state"]
            p = local["pending"]
            self.pending_inputs, self.pending_logits = p["inputs"], p["logits"]
            self.pending_values, self.pending_teacher = p["values"], p["teacher"]
        else:
            self.notes.append("resume: the vector env cannot restore its episodes; environments restarted")
            self._start_episodes(self.venv.reset())
        ckpt.set_rng_state(local["rng"], self.generator)

    def _resume_replay(self, update: int) -> None:
        path = self._replay_path()
        saved = ckpt.read_checkpoint(path) if path.exists() else None
        if saved is None or int(saved["update"]) != update:
            found = "none" if saved is None else f"one of update {saved['update']}"
            self.notes.append(f"resume: no DAgger replay of update {update} in {path} ({found}); it starts empty")
            return
        self.replay.load_state_dict(saved["replay"])


def _seed_all(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def _progress_bar(total_steps: int, done_steps: int):
    from tqdm import tqdm

    return tqdm(total=total_steps, initial=done_steps, unit="step", unit_scale=True, dynamic_ncols=True,
                desc="train", file=sys.stderr, mininterval=1.0)
