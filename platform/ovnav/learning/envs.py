"""The training envs: ObjectNav episodes batched for the trainer (``trainer.VectorEnv``).

``WorkerEnvs`` runs each env in a worker process (the nav package's ``VectorObjectNavEnv``);
``InProcessEnvs`` steps N ``ObjectNavEnv`` one after the other in this process (no extra processes
or render contexts: the right choice when the CPU is contended).

Both give the trainer batched observations with the teacher's label of each state in
``teacher_action`` and the goal's heading code in ``goal_heading`` (``ovnav.nav.goal_heading``; -1 unless the env
config asks for it); a finished env is reset at once and reports its episode's success, SPL and
collisions in ``infos[i]["episode"]``. ``get_state``/``set_state`` carry the episodes in flight
into a checkpoint, so that ``platform train --resume`` continues them exactly.

``wrap`` (``nav.vector_env.EnvWrapper``) turns each ``ObjectNavEnv`` into the env that is stepped, e.g.
predicted goal masks (``perception.predicted_masks.wrap_env``); when the wrapper moves the simulator's
mask to ``info["gt_goal_mask"]``, the batch carries it as ``seg_target`` (the L_seg target stays GT).
"""

from dataclasses import replace
from pathlib import Path

import numpy as np

from ovnav.errors import UserError

BATCHED_KEYS = ("rgb", "goal_mask", "goal_embedding", "prev_action", "bumped", "depth_m", "visits", "turns",
                "episode_pose")


def stack_observations(observations: list[dict], teacher_actions: list[int], goal_headings: list[int],
                       gt_masks: list[np.ndarray | None] | None = None) -> dict[str, np.ndarray]:
    """Per-env observation dicts -> (N, ...) arrays of ``BATCHED_KEYS`` + ``teacher_action`` + ``goal_heading``,
    and ``seg_target`` (N, H, W) when every env reported its GT mask (``info["gt_goal_mask"]``)."""
    batch = {key: np.stack([np.asarray(o[key]) for o in observations]) for key in BATCHED_KEYS}
    batch["teacher_action"] = np.asarray(teacher_actions, dtype=np.int64)
    batch["goal_heading"] = np.asarray(goal_headings, dtype=np.int64)
    return add_seg_target(batch, gt_masks or [])


def add_seg_target(batch: dict[str, np.ndarray], gt_masks: list[np.ndarray | None]) -> dict[str, np.ndarray]:
    """``batch`` with ``seg_target`` (N, H, W) when every env reported its GT mask, else unchanged."""
    if gt_masks and all(m is not None for m in gt_masks):
        batch["seg_target"] = np.stack([np.asarray(m) for m in gt_masks])
    return batch


class InProcessEnvs:
    """N ``ObjectNavEnv`` in this process; env i is seeded with ``seed * 1000 + i`` on its first reset."""

    def __init__(self, env_config, num_envs: int, seed: int, wrap=None):
        from ovnav.nav.env import ObjectNavEnv, embed_goal_texts
        from ovnav.nav.episodes import load

        episodes = load(env_config.episodes)
        embeddings = embed_goal_texts([e.goal_text for e in episodes], env_config.text_encoder)
        self.num_envs = num_envs
        self.seed = seed
        self.envs = [ObjectNavEnv(env_config, episodes, embeddings, world_seed=seed * 1000 + i)
                     for i in range(num_envs)]
        if wrap is not None:
            self.envs = [wrap(env) for env in self.envs]
        self._obs: list[dict] = [{} for _ in range(num_envs)]
        self._teacher = [-1] * num_envs
        self._goal_heading = [-1] * num_envs
        self._gt_mask: list[np.ndarray | None] = [None] * num_envs

    def _keep(self, i: int, obs: dict, info: dict) -> None:
        self._obs[i], self._teacher[i] = obs, int(info.get("teacher_action", -1))
        self._goal_heading[i] = int(info.get("goal_heading", -1))
        self._gt_mask[i] = info.get("gt_goal_mask")

    def reset(self) -> dict[str, np.ndarray]:
        for i, env in enumerate(self.envs):
            self._keep(i, *env.reset(seed=self.seed * 1000 + i))
        return stack_observations(self._obs, self._teacher, self._goal_heading, self._gt_mask)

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
                self._keep(i, *env.reset())
            else:
                self._keep(i, obs, info)
            infos.append(info)
        return stack_observations(self._obs, self._teacher, self._goal_heading, self._gt_mask), rewards, dones, infos

    def get_state(self) -> list[dict | None]:
        """Every env's episode in flight (``ObjectNavEnv.get_state``; a wrapper's own random draws,
        e.g. lighting augmentation, are not part of it)."""
        return [env.unwrapped.get_state() for env in self.envs]

    def set_state(self, states: list[dict | None]) -> None:
        if len(states) != self.num_envs:
            raise ValueError(f"got {len(states)} env states for {self.num_envs} envs")
        for env, state in zip(self.envs, states):
            env.unwrapped.set_state(state)

    def close(self) -> None:
        for env in self.envs:
            env.close()


def env_config_for(episodes: Path, camera: str, image_size_px: tuple[int, int] | None, teacher: str | None,
                   text_encoder: str, goal_heading: bool = False):
    """The nav ``EnvConfig`` of a training run (episodes drawn at random, teacher labels on; with ``goal_heading``
    the goal-heading codes too)."""
    from ovnav.nav.env import EnvConfig

    if not Path(episodes).exists():
        raise UserError(f"--episodes {episodes}: no such file; make one with 'platform episodes generate'")
    config = EnvConfig(episodes=str(episodes), camera=camera, teacher=teacher, text_encoder=text_encoder,
                       goal_heading=goal_heading)
    if image_size_px is not None:
        config = replace(config, image_size_px=image_size_px)
    return config


class WorkerEnvs:
    """The nav package's ``VectorObjectNavEnv`` (one spawned worker process per env) for the trainer.

    A worker that died and was restarted ends its episode without statistics (not counted).
    """

    def __init__(self, env_config, num_envs: int, seed: int, wrap=None):
        from ovnav.nav.vector_env import VectorObjectNavEnv

        self.num_envs = num_envs
        self.venv = VectorObjectNavEnv(env_config, num_envs, seed=seed, wrap=wrap)

    @staticmethod
    def _batch(obs: dict[str, np.ndarray], infos: list[dict]) -> dict[str, np.ndarray]:
        from ovnav.nav.vector_env import teacher_actions

        batch = {**{key: obs[key] for key in BATCHED_KEYS}, "teacher_action": teacher_actions(infos),
                 "goal_heading": teacher_actions(infos, "goal_heading")}
        return add_seg_target(batch, [info.get("gt_goal_mask") for info in infos])

    def reset(self) -> dict[str, np.ndarray]:
        obs, infos = self.venv.reset()
        return self._batch(obs, infos)

    def step(self, actions: np.ndarray):
        obs, rewards, terminated, truncated, infos = self.venv.step(actions)
        dones = terminated | truncated
        out_infos = []
        for i, info in enumerate(infos):
            final = info.get("final_info")
            if dones[i] and final is not None:
                info = {**info, "episode": {"success": float(final["success"]), "spl": float(final["spl"]),
                                            "collisions": float(final["collisions"])}}
            out_infos.append(info)
        return self._batch(obs, infos), rewards, dones, out_infos

    def get_state(self) -> list[dict | None]:
        return self.venv.get_state()

    def set_state(self, states: list[dict | None]) -> None:
        self.venv.set_state(states)

    def close(self) -> None:
        self.venv.close()


def make_training_envs(env_config, num_envs: int, seed: int, in_process: bool = False, wrap=None):
    """The batched envs of one rank: worker processes (default) or all in this process."""
    if in_process:
        return InProcessEnvs(env_config, num_envs, seed, wrap)
    return WorkerEnvs(env_config, num_envs, seed, wrap)
