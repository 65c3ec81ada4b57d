"""The training envs: ObjectNav episodes batched for the trainer (``trainer.VectorEnv``).

``InProcessEnvs`` steps N ``ObjectNavEnv`` one after the other in this process (no extra render
contexts: the right choice when the CPU is contended or N = 1).

Both give the trainer batched observations with the teacher's label of each state in
``teacher_action``; a finished env is reset at once and reports its episode's success, SPL and
collisions in ``infos[i]["episode"]``.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np

from ovnav.errors import UserError

BATCHED_KEYS = ("rgb", "goal_mask", "goal_embedding", "prev_action")


def stack_observations(observations: list[dict], teacher_actions: list[int]) -> dict[str, np.ndarray]:
    """Per-env observation dicts -> (N, ...) arrays of ``BATCHED_KEYS`` + ``teacher_action``."""
    batch = {key: np.stack([np.asarray(o[key]) for o in observations]) for key in BATCHED_KEYS}
    batch["teacher_action"] = np.asarray(teacher_actions, dtype=np.int64)
    return batch


class InProcessEnvs:
    """N ``ObjectNavEnv`` in this process; env i is seeded with ``seed * 1000 + i`` on its first reset."""

    def __init__(self, env_config, num_envs: int, seed: int):
        from ovnav.nav.env import ObjectNavEnv, embed_goal_texts
        from ovnav.nav.episodes import load

        episodes = load(env_config.episodes)
        embeddings = embed_goal_texts([e.goal_text for e in episodes], env_config.text_encoder)
        self.num_envs = num_envs
        self.seed = seed
        self.envs = [ObjectNavEnv(env_config, episodes, embeddings, world_seed=seed * 1000 + i)
                     for i in range(num_envs)]
        self._obs: list[dict] = [{} for _ in range(num_envs)]
        self._teacher = [-1] * num_envs

    def reset(self) -> dict[str, np.ndarray]:
        for i, env in enumerate(self.envs):
            obs, info = env.reset(seed=self.seed * 1000 + i)
            self._obs[i], self._teacher[i] = obs, int(info.get("teacher_action", -1))
        return stack_observations(self._obs, self._teacher)

    def step(self, actions: np.ndarray):
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict] = []
        for i, (env, action) in enumerate(zip(self.envs, np.asarray(actions))):
            obs, reward, terminated, truncated, info = env.step(int(action))
            rewards[i] = reward
            dones[i] = terminated or truncated
            if dones[i]:
                info = {**info, "episode": {"success": float(info["success"]), "spl": float(info["spl"]),
                                            "collisions": float(info["collisions"])}}
                obs, reset_info = env.reset()
                self._teacher[i] = int(reset_info.get("teacher_action", -1))
            else:
                self._teacher[i] = int(info.get("teacher_action", -1))
            self._obs[i] = obs
            infos.append(info)
        return stack_observations(self._obs, self._teacher), rewards, dones, infos

    def close(self) -> None:
        for env in self.envs:
            env.close()


def env_config_for(episodes: Path, camera: str, image_size_px: tuple[int, int] | None, teacher: str | None,
                   text_encoder: str):
    """The nav ``EnvConfig`` of a training run (episodes drawn at random, teacher labels on)."""
    from ovnav.nav.env import EnvConfig

    if not Path(episodes).exists():
        raise UserError(f"--episodes {episodes}: no such file; make one with 'platform episodes generate'")
    config = EnvConfig(episodes=str(episodes), camera=camera, teacher=teacher, text_encoder=text_encoder)
    if image_size_px is not None:
        config = replace(config, image_size_px=image_size_px)
    return config


def make_training_envs(env_config, num_envs: int, seed: int):
    """The batched envs of one rank."""
    return InProcessEnvs(env_config, num_envs, seed)
