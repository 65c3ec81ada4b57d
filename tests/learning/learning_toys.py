"""A tiny deterministic corridor env and a per-step MLP agent, for the algorithm tests only.

Corridor: the goal is ``d`` forward moves away (d uniform in 1..max_d at reset); the observation is
the one-hot of the remaining distance; STOP at d = 0 succeeds (+5), STOP elsewhere fails, each
step costs 0.001, turning in place (actions 2, 3) counts as a collision. The teacher moves forward
until d = 0, then stops. Episodes cap at ``max_steps``.
"""

import numpy as np
import torch

NUM_ACTIONS = 4


class CorridorVecEnv:
    def __init__(self, num_envs: int, seed: int, max_d: int = 4, max_steps: int = 20):
        self.num_envs, self.max_d, self.max_steps = num_envs, max_d, max_steps
        self.rng = np.random.default_rng(seed)
        self.d = np.zeros(num_envs, dtype=np.int64)
        self.start_d = np.zeros(num_envs, dtype=np.int64)
        self.t = np.zeros(num_envs, dtype=np.int64)
        self.collisions = np.zeros(num_envs, dtype=np.int64)

    def _reset_env(self, i: int) -> None:
        self.d[i] = self.start_d[i] = self.rng.integers(1, self.max_d + 1)
        self.t[i] = 0
        self.collisions[i] = 0

    def _obs(self) -> dict[str, np.ndarray]:
        state = np.zeros((self.num_envs, self.max_d + 1), dtype=np.float32)
        state[np.arange(self.num_envs), self.d] = 1.0
        return {"state": state, "teacher_action": np.where(self.d > 0, 1, 0)}

    def reset(self) -> dict[str, np.ndarray]:
        for i in range(self.num_envs):
            self._reset_env(i)
        return self._obs()

    def step(self, actions: np.ndarray):
        rewards = np.full(self.num_envs, -0.001, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos = [{} for _ in range(self.num_envs)]
        for i, a in enumerate(np.asarray(actions)):
            self.t[i] += 1
            success = False
            if a == 0:
                success = bool(self.d[i] == 0)
                rewards[i] += 5.0 * success
                dones[i] = True
            elif a == 1:
                self.d[i] = max(0, self.d[i] - 1) if self.d[i] > 0 else 0
            else:
                self.collisions[i] += 1
            if self.t[i] >= self.max_steps:
                dones[i] = True
            if dones[i]:
                spl = float(success) * self.start_d[i] / max(self.start_d[i], self.t[i] - 1)
                infos[i]["episode"] = {"success": float(success), "spl": spl, "collisions": float(self.collisions[i])}
                self._reset_env(i)
        return self._obs(), rewards, dones, infos

    def get_state(self) -> dict:
        return {"rng": self.rng.bit_generator.state, "d": self.d.copy(), "start_d": self.start_d.copy(),
                "t": self.t.copy(), "collisions": self.collisions.copy()}

    def set_state(self, state: dict) -> None:
        self.rng.bit_generator.state = state["rng"]
        for key in ("d", "start_d", "t", "collisions"):
            setattr(self, key, np.asarray(state[key]).copy())

    def close(self) -> None:
        pass


class MLPAgent:
    """Per-step MLP actor-critic implementing ``TrainablePolicy`` (no memory across steps)."""

    num_actions = NUM_ACTIONS

    def __init__(self, obs_dim: int, seed: int = 0):
        torch.manual_seed(seed)
        self.network = torch.nn.ModuleDict({
            "body": torch.nn.Sequential(torch.nn.Linear(obs_dim, 32), torch.nn.Tanh()),
            "actor": torch.nn.Linear(32, NUM_ACTIONS),
            "critic": torch.nn.Linear(32, 1),
        })

    def frame_inputs(self, obs):
        return {"state": torch.as_tensor(obs["state"])}

    def initial_state(self, num_envs):
        return {"steps_seen": torch.zeros(num_envs, dtype=torch.long)}

    def act(self, inputs, episode_step, state):
        h = self.network["body"](inputs["state"])
        seen = torch.where(episode_step == 0, 0, state["steps_seen"]) + 1
        return self.network["actor"](h), self.network["critic"](h).squeeze(-1), {"steps_seen": seen}

    def forward_chunks(self, inputs, position_ids, valid):
        h = self.network["body"](inputs["state"])
        return self.network["actor"](h), self.network["critic"](h).squeeze(-1), {"seg": torch.zeros(())}
