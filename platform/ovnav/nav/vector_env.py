"""N ``ObjectNavEnv`` copies in worker processes (spawned: each has its own GL context).

    with VectorObjectNavEnv(EnvConfig(episodes=..., teacher="expert"), n_envs=8, seed=0) as envs:
        obs, infos = envs.reset()                         # obs: dict of (N, ...) arrays
        obs, rewards, terminated, truncated, infos = envs.step(actions)   # actions (N,) ints
        labels = teacher_actions(infos)                    # (N,) int64, for DAgger

Batches: every observation key is stacked along a new first axis (``goal_text``: an (N,) object
array of str); ``rewards`` (N,) float32, ``terminated`` / ``truncated`` (N,) bool, ``infos`` a list of
N dicts. Automatic reset: when an env's episode ends, its worker resets at once and returns the new
episode's first observation; the finished episode's info is in ``infos[i]["final_info"]`` and its last
observation in ``infos[i]["final_observation"]``.

A worker that dies (crash, kill, a step over ``step_timeout_s``) is restarted with a fresh env; that
env's slot reports ``truncated=True`` and ``infos[i]["worker_restarted"] = "<reason>"`` while the other
envs go on; ``restart_log`` keeps every event. Workers ignore SIGINT, so Ctrl-C reaches only the main
process, whose ``close()`` (also on leaving the ``with`` block) stops them all.

``wrap`` (a picklable callable, e.g. ``functools.partial(perception.predicted_masks.wrap_env,
segmenter="embedded")``) is applied to each worker's env inside the worker, so a segmenter or an
observation transform runs where the frames are rendered.
"""

import multiprocessing as mp
import signal
import sys
import time
import traceback
from dataclasses import dataclass
from typing import Any, Callable

import gymnasium as gym
import numpy as np

from ovnav.nav.env import EnvConfig, ObjectNavEnv, embed_goal_texts
from ovnav.nav.episodes import load


EnvWrapper = Callable[[gym.Env], gym.Env]
"""Turns a worker's ``ObjectNavEnv`` into the env that is stepped (must pickle: it crosses to the worker)."""


def _worker(conn, config: EnvConfig, goal_embeddings: dict, world_seed: int, wrap: EnvWrapper | None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    env = None
    try:
        env = ObjectNavEnv(config, goal_embeddings=goal_embeddings, world_seed=world_seed)
        if wrap is not None:
            env = wrap(env)
        while True:
            command, arg = conn.recv()
            if command == "reset":
                conn.send(("ok", env.reset(seed=arg)))
            elif command == "step":
                obs, reward, terminated, truncated, info = env.step(arg)
                if terminated or truncated:
                    final_obs, final_info = obs, info
                    obs, info = env.reset()
                    info = {**info, "final_info": final_info, "final_observation": final_obs}
                conn.send(("ok", (obs, reward, terminated, truncated, info)))
            elif command == "get_state":
                conn.send(("ok", env.unwrapped.get_state()))
            elif command == "set_state":
                env.unwrapped.set_state(arg)
                conn.send(("ok", None))
            elif command == "close":
                break
            else:
                conn.send(("error", f"unknown command {command!r}"))
    except (EOFError, KeyboardInterrupt):
        pass
    except Exception:  # report the failure to the parent, which restarts the worker
        try:
            conn.send(("error", traceback.format_exc()))
        except (BrokenPipeError, OSError):
            pass
    finally:
        if env is not None:
            env.close()
        conn.close()


@dataclass
class RestartEvent:
    env_index: int
    reason: str
    time_s: float


class WorkerDied(RuntimeError):
    pass


def stack_observations(observations: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """A list of N observation dicts -> one dict of (N, ...) arrays (``goal_text``: object array)."""
    out = {}
    for key in observations[0]:
        values = [o[key] for o in observations]
        out[key] = np.array(values, dtype=object) if isinstance(values[0], str) else np.stack(
            [np.asarray(v) for v in values])
    return out


def teacher_actions(infos: list[dict[str, Any]], key: str = "teacher_action") -> np.ndarray:
    """(N,) int64 teacher labels for the observations just returned (-1 where an env has no teacher); with
    ``key="goal_heading"`` the goal-heading codes that come with them."""
    return np.array([int(i.get(key, -1)) for i in infos], np.int64)


class VectorObjectNavEnv:
    """``n_envs`` environments in spawned worker processes (see the module docstring)."""

    def __init__(self, config: EnvConfig, n_envs: int, seed: int = 0,
                 goal_embeddings: dict[str, np.ndarray] | None = None, step_timeout_s: float = 300.0,
                 start_method: str = "spawn", wrap: EnvWrapper | None = None):
        if n_envs < 1:
            raise ValueError(f"n_envs must be at least 1, got {n_envs}")
        self.config = config
        self.n_envs = n_envs
        self.seed = seed
        self.step_timeout_s = step_timeout_s
        self.wrap = wrap
        self.goal_embeddings = goal_embeddings or embed_goal_texts(
            [e.goal_text for e in load(config.episodes)], config.text_encoder)
        self._ctx = mp.get_context(start_method)
        self._procs: list[Any] = [None] * n_envs
        self._conns: list[Any] = [None] * n_envs
        self._starts = [0] * n_envs
        self.restart_log: list[RestartEvent] = []
        self._closed = False
        for i in range(n_envs):
            self._start(i)

    # -- workers ----------------------------------------------------------------------------------
    def _start(self, i: int) -> None:
        parent, child = self._ctx.Pipe()
        world_seed = self.seed + i + 10_000 * self._starts[i]
        proc = self._ctx.Process(target=_worker, args=(child, self.config, self.goal_embeddings, world_seed, self.wrap),
                                 name=f"ovnav-env-{i}", daemon=True)
        proc.start()
        child.close()
        self._procs[i], self._conns[i] = proc, parent
        self._starts[i] += 1

    def _stop(self, i: int) -> None:
        proc, conn = self._procs[i], self._conns[i]
        if conn is not None:
            try:
                while conn.poll(0.05):  # a reply still in flight (e.g. after Ctrl-C) would block the worker
                    conn.recv()
                conn.send(("close", None))
            except (EOFError, BrokenPipeError, OSError):
                pass
        if proc is not None:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()
                proc.join(timeout=5)
        if conn is not None:
            conn.close()
        self._procs[i] = self._conns[i] = None

    def _receive(self, i: int) -> Any:
        conn, proc = self._conns[i], self._procs[i]
        deadline = time.monotonic() + self.step_timeout_s
        while True:
            try:
                if conn.poll(0.1):
                    status, payload = conn.recv()
                    if status != "ok":
                        raise WorkerDied(f"worker raised: {payload.strip().splitlines()[-1]}")
                    return payload
            except (EOFError, ConnectionResetError, OSError) as err:
                raise WorkerDied(f"worker connection lost ({type(err).__name__})") from err
            if not proc.is_alive():
                raise WorkerDied(f"worker process exited with code {proc.exitcode}")
            if time.monotonic() > deadline:
                raise WorkerDied(f"worker did not answer within {self.step_timeout_s:.0f} s")

    def _restart(self, i: int, reason: str) -> tuple[dict, dict]:
        self.restart_log.append(RestartEvent(i, reason, time.time()))
        sys.stderr.write(f"ovnav vector env: worker {i} died ({reason}); restarting it\n")
        proc = self._procs[i]
        if proc is not None and proc.is_alive():
            proc.kill()
        self._stop(i)
        self._start(i)
        self._conns[i].send(("reset", self.seed + i + 10_000 * (self._starts[i] - 1)))
        obs, info = self._receive(i)
        return obs, {**info, "worker_restarted": reason}

    def _send_all(self, command: str, args: list[Any]) -> list[str | None]:
        """Send to every worker; returns per env the failure reason or None."""
        failures: list[str | None] = [None] * self.n_envs
        for i, arg in enumerate(args):
            try:
                self._conns[i].send((command, arg))
            except (BrokenPipeError, OSError) as err:
                failures[i] = f"worker connection lost ({type(err).__name__})"
        return failures

    # -- API --------------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> tuple[dict[str, np.ndarray], list[dict]]:
        """Reset every env (env i with seed ``seed + i``, default the constructor's seed)."""
        base = self.seed if seed is None else seed
        failures = self._send_all("reset", [base + i for i in range(self.n_envs)])
        observations, infos = [], []
        for i in range(self.n_envs):
            try:
                if failures[i]:
                    raise WorkerDied(failures[i])
                obs, info = self._receive(i)
            except WorkerDied as err:
                obs, info = self._restart(i, str(err))
            observations.append(obs)
            infos.append(info)
        return stack_observations(observations), infos

    def step(self, actions) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        actions = np.asarray(actions).reshape(-1)
        if len(actions) != self.n_envs:
            raise ValueError(f"got {len(actions)} actions for {self.n_envs} envs")
        failures = self._send_all("step", [int(a) for a in actions])
        observations, infos = [], []
        rewards = np.zeros(self.n_envs, np.float32)
        terminated = np.zeros(self.n_envs, bool)
        truncated = np.zeros(self.n_envs, bool)
        for i in range(self.n_envs):
            try:
                if failures[i]:
                    raise WorkerDied(failures[i])
                obs, rewards[i], terminated[i], truncated[i], info = self._receive(i)
            except WorkerDied as err:
                obs, info = self._restart(i, str(err))
                truncated[i] = True
            observations.append(obs)
            infos.append(info)
        return stack_observations(observations), rewards, terminated, truncated, infos

    def get_state(self) -> list[dict | None]:
        """Each worker env's ``ObjectNavEnv.get_state`` (raises ``WorkerDied`` if a worker is gone:
        a state with a hole in it would not resume exactly)."""
        failures = self._send_all("get_state", [None] * self.n_envs)
        for reason in failures:
            if reason:
                raise WorkerDied(reason)
        return [self._receive(i) for i in range(self.n_envs)]

    def set_state(self, states: list[dict | None]) -> None:
        """Continue every worker env from ``get_state`` (one state per env)."""
        if len(states) != self.n_envs:
            raise ValueError(f"got {len(states)} env states for {self.n_envs} envs")
        failures = self._send_all("set_state", list(states))
        for i, reason in enumerate(failures):
            if reason:
                raise WorkerDied(reason)
            self._receive(i)

    @property
    def worker_pids(self) -> list[int | None]:
        return [p.pid if p is not None else None for p in self._procs]

    @property
    def alive_workers(self) -> int:
        return sum(1 for p in self._procs if p is not None and p.is_alive())

    def close(self) -> None:
        """Stop every worker (idempotent)."""
        if self._closed:
            return
        self._closed = True
        for i in range(self.n_envs):
            self._stop(i)

    def __enter__(self) -> "VectorObjectNavEnv":
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
