"""Evaluating a policy on an episode file: per-episode results, summaries and trajectory pictures.

A policy is anything with ``reset()`` at episode start and ``act(obs, env) -> int``. Teachers become
policies through ``TeacherPolicy`` (they read ``env.privileged_state()``); trained checkpoints through
``load_policy`` (the policy package's checkpoint API, see ``CHECKPOINT_HOOK``), and the env then embeds
goals with the text encoder the checkpoint was trained with. Episodes run grouped by
scene (each scene is loaded once) and once per seed; the seed drives the policy's randomness and the
env's generator (seed ``s``: episode ``i`` resets with ``seed = s * 1_000_003 + i``).
"""

import functools
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Protocol

import numpy as np

from ovnav.errors import UserError
from ovnav.nav.action_audit import new_matrix
from ovnav.nav.env import EnvConfig, ObjectNavEnv
from ovnav.nav.episodes import Episode
from ovnav.nav.metrics import EpisodeResult
from ovnav.nav.stop_offset import StopCandidates, stop_margin
from ovnav.nav.teachers import TEACHERS, build_teacher
from ovnav.paths import resolve_policy_path
from ovnav.policy.goal_memory import GoalMemory
from ovnav.sim.camera import profile as camera_profile

CHECKPOINT_HOOK = "ovnav.policy.checkpoint:load_navigation_policy"
"""``load_navigation_policy(path, seed, temperature, predicted_masks=..., camera=...) -> policy`` with
``reset(seed)`` and ``act(obs, env) -> int``."""


class Policy(Protocol):
    def reset(self, seed: int) -> None:
        """Start an episode; a sampling checkpoint draws that episode's actions from ``seed``."""

    def act(self, obs: dict[str, Any], env: ObjectNavEnv) -> int: ...


class TeacherPolicy:
    """A privileged teacher driving the env."""

    def __init__(self, name: str, seed: int):
        self.teacher = build_teacher(name, seed)
        self._fresh = True

    def reset(self, seed: int) -> None:
        """Start an episode (a teacher keeps the random stream it was built with)."""
        self._fresh = True

    def act(self, obs: dict[str, Any], env: ObjectNavEnv) -> int:
        state = env.unwrapped.privileged_state()
        if self._fresh:
            self.teacher.reset(state)
            self._fresh = False
        return int(self.teacher.act(state))


def load_policy(spec: str, seed: int, temperature: float = 0.0, predicted_masks: bool = False,
                camera: str | None = None) -> Policy:
    """A teacher name (``expert``, ``shortest-path``, ``random``), a checkpoint path or the name of a
    shipped policy under ``policies/`` (``ovsegdt``); a checkpoint acts greedily at ``temperature`` 0,
    else draws its actions from softmax(logits / temperature) (seeded by ``seed``), on a segmenter's masks
    (``predicted_masks``) without its arrival STOP, and places its arrival STOP's and depth explorer's points for
    the env's camera profile ``camera`` (default: its config's field of view and camera height)."""
    if spec in TEACHERS:
        return TeacherPolicy(spec, seed)
    try:
        path = resolve_policy_path(spec)
    except UserError as err:
        raise UserError(f"{err}; teachers: {', '.join(TEACHERS)}") from None
    module_name, func = CHECKPOINT_HOOK.split(":")
    try:
        module = __import__(module_name, fromlist=[func])
    except ImportError as err:
        raise UserError(f"evaluating checkpoints needs {module_name} ({err}); it is not installed in this "
                        "checkout yet") from err
    return getattr(module, func)(path, seed=seed, temperature=temperature, predicted_masks=predicted_masks,
                                 camera=None if camera is None else camera_profile(camera))


@dataclass
class EvalRun:
    results: list[EpisodeResult] = field(default_factory=list)
    trajectories: dict[str, dict[str, Any]] = field(default_factory=dict)
    """episode id -> {"scene", "path_xy_m" (N, 2), "final_pose"} for the pictured episodes (seed 0)."""
    seg_metrics: Any = None
    """Per-frame segmentation metrics (``ovnav.perception.metrics``) when masks were predicted."""


def run_episode(env: ObjectNavEnv, policy: Policy, episode: Episode, seed: int, index: int,
                stop_margins: bool = False) -> EpisodeResult:
    """One episode; when the env has a teacher (``EnvConfig.teacher``), its label of every state the
    policy acts in is counted against the action taken (``EpisodeResult.action_audit``). ``stop_margins``:
    a checkpoint's STOP margins are kept where a raised STOP logit could first win
    (``EpisodeResult.stop_candidates``, ``ovnav.nav.stop_offset``), and, when the observation has the depth image,
    the distances to where the goal was seen where an arrival STOP could first fire (``arrival_candidates``, from a
    ``GoalMemory`` with the env camera's field of view)."""
    episode_seed = seed * 1_000_003 + index
    obs, info = env.reset(seed=episode_seed, options={"episode_id": episode.episode_id})
    policy.reset(episode_seed)
    audit = new_matrix(env.action_space.n) if "teacher_action" in info else None
    candidates = StopCandidates() if stop_margins else None
    arrivals = StopCandidates() if stop_margins and obs.get("depth_m") is not None else None
    memory = GoalMemory(camera_profile(env.unwrapped.config.camera).hfov_deg) if arrivals is not None else None
    terminated = truncated = False
    while not (terminated or truncated):
        if candidates is None:
            action = policy.act(obs, env)
        else:
            action, probs, _ = policy.decide(obs)
            row = (env.unwrapped.stop_would_succeed(), info["path_m"], info["collisions"], info["distance_to_goal_m"])
            candidates.observe(info["step"], stop_margin(probs), *row)
            if arrivals is not None:
                seen_m = memory.observe(obs["depth_m"], obs["goal_mask"], float(obs["odom.x_m"]),
                                        float(obs["odom.y_m"]), float(obs["odom.yaw_rad"]))
                if math.isfinite(seen_m):
                    arrivals.observe(info["step"], seen_m, *row)
        if audit is not None:
            audit[info["teacher_action"], action] += 1
        obs, _, terminated, truncated, info = env.step(action)
    return EpisodeResult(
        episode_id=episode.episode_id, scene=episode.scene, category=episode.goal_set.category,
        goal_text=episode.goal_text, success=bool(info["success"]), spl=float(info["spl"]),
        collisions=int(info["collisions"]), steps=int(info["step"]), path_m=float(info["path_m"]),
        geodesic_distance_m=episode.geodesic_distance_m, final_distance_m=float(info["distance_to_goal_m"]),
        seed=seed, stopped=bool(terminated), closest_distance_m=float(info["closest_distance_m"]),
        goal_first_seen_step=info["goal_first_seen_step"], action_audit=None if audit is None else audit.tolist(),
        stop_candidates=None if candidates is None else candidates.rows,
        arrival_candidates=None if arrivals is None else arrivals.rows,
    )


def evaluate(config: EnvConfig, episodes: list[Episode], policy_spec: str, seeds: list[int],
             pictures: int = 0, progress: Callable[[], None] | None = None,
             wrap: Callable[[ObjectNavEnv], Any] | None = None, workers: int = 1,
             temperature: float = 0.0, stop_margins: bool = False, predicted_masks: bool = False) -> EvalRun:
    """Run every episode once per seed; keep the trajectories of the first ``pictures`` episodes.

    ``wrap`` turns the env into the one the policy sees (e.g. predicted goal masks,
    ``ovnav.perception.predicted_masks.wrap_env``); a wrapper's ``seg_metrics`` end up in the run.
    ``workers`` > 1 deals the episodes to that many spawned processes (``wrap`` must then pickle);
    every episode keeps its reset seed, which also seeds a sampling checkpoint's draws, so checkpoints
    (greedy or sampled), the expert and shortest path give the same records, while the random
    teacher's and a wrapper's random draws come from other streams. ``temperature`` > 0: checkpoints
    draw their actions instead of taking the argmax. ``stop_margins``: keep a greedy checkpoint's
    ``EpisodeResult.stop_candidates`` (``ovnav.nav.stop_offset``). ``predicted_masks``: ``wrap`` gives a segmenter's
    masks, so checkpoints run without their arrival STOP (``NavigationPolicy.arrival_stop_m``)."""
    ordered = sorted(episodes, key=lambda e: e.scene)
    pictured = {e.episode_id for e in episodes[:pictures]}
    load = functools.partial(load_policy, predicted_masks=predicted_masks, camera=config.camera)
    first = load(policy_spec, seeds[0], temperature)
    if stop_margins and (temperature > 0 or not hasattr(first, "decide")):
        raise UserError(f"STOP margins replay only a greedy checkpoint's episodes; {policy_spec} is "
                        f"{'sampled' if temperature > 0 else 'a teacher'} (drop --sample/--temperature, or "
                        "give a checkpoint)")
    acting_config = getattr(first, "config", None)
    if stop_margins and (getattr(acting_config, "explore_until_seen", False)
                         or getattr(acting_config, "approach_seen_goal", False)):
        raise UserError(f"STOP margins replay the network's own STOPs, but {policy_spec}'s depth explorer drives "
                        "instead of it, so a raised STOP would not end those steps; sweep a copy without it "
                        "(platform policy stop-offset CKPT --offset 0 --explore off --approach off --out DIR)")
    trained_with = getattr(acting_config, "text_encoder", None)
    if trained_with and trained_with != config.text_encoder:
        config = replace(config, text_encoder=trained_with)  # goal embeddings as the checkpoint expects
    if workers > 1:
        return _evaluate_in_workers(config, ordered, policy_spec, temperature, seeds, pictured, progress, wrap,
                                    workers, stop_margins, predicted_masks)
    run = EvalRun()
    base = ObjectNavEnv(config, episodes=ordered)
    env = wrap(base) if wrap is not None else base
    try:
        for seed in seeds:
            policy = first if seed == seeds[0] else load(policy_spec, seed, temperature)
            for index, episode in enumerate(ordered):
                run.results.append(run_episode(env, policy, episode, seed, index, stop_margins))
                if seed == seeds[0] and episode.episode_id in pictured:
                    run.trajectories[episode.episode_id] = {
                        "scene": episode.scene,
                        "path_xy_m": np.array(base.trajectory_xy_m),
                        "final_pose": base.privileged_state().pose,
                    }
                if progress is not None:
                    progress()
    finally:
        env.close()
    run.seg_metrics = getattr(env, "seg_metrics", None)
    return run


_WORKER: dict[str, Any] = {}
"""A worker process's env, wrapped env and policies (one per seed), made by ``_start_worker``."""


def _start_worker(config: EnvConfig, ordered: list[Episode], policy_spec: str, temperature: float, wrap,
                  threads: int, stop_margins: bool, predicted_masks: bool) -> None:
    import torch

    torch.set_num_threads(threads)
    base = ObjectNavEnv(config, episodes=ordered)
    _WORKER.update(base=base, env=wrap(base) if wrap is not None else base, policy_spec=policy_spec,
                   temperature=temperature, policies={}, ordered=ordered, stop_margins=stop_margins,
                   predicted_masks=predicted_masks)


def _worker_episode(task: tuple[int, int, bool]) -> tuple[EpisodeResult, dict | None, Any]:
    """One episode in a worker: (result, its trajectory when asked, the wrapper's fresh seg metrics)."""
    seed, index, keep_trajectory = task
    w = _WORKER
    if seed not in w["policies"]:
        w["policies"][seed] = load_policy(w["policy_spec"], seed, w["temperature"], w["predicted_masks"],
                                          w["base"].config.camera)
    env, base, episode = w["env"], w["base"], w["ordered"][index]
    if hasattr(env, "seg_metrics"):
        env.seg_metrics = type(env.seg_metrics)()
    result = run_episode(env, w["policies"][seed], episode, seed, index, w["stop_margins"])
    trajectory = None
    if keep_trajectory:
        trajectory = {"scene": episode.scene, "path_xy_m": np.array(base.trajectory_xy_m),
                      "final_pose": base.privileged_state().pose}
    return result, trajectory, getattr(env, "seg_metrics", None)


def _evaluate_in_workers(config, ordered, policy_spec, temperature, seeds, pictured, progress, wrap,
                         workers, stop_margins, predicted_masks) -> EvalRun:
    import multiprocessing as mp
    import os

    tasks = [(seed, index, seed == seeds[0] and episode.episode_id in pictured)
             for seed in seeds for index, episode in enumerate(ordered)]
    threads = max(1, (os.cpu_count() or 1) // workers)
    run = EvalRun()
    with mp.get_context("spawn").Pool(workers, _start_worker,
                                       (config, ordered, policy_spec, temperature, wrap, threads,
                                        stop_margins, predicted_masks)) as pool:
        for (seed, index, _), (result, trajectory, seg) in zip(tasks, pool.imap(_worker_episode, tasks)):
            run.results.append(result)
            if trajectory is not None:
                run.trajectories[ordered[index].episode_id] = trajectory
            if seg is not None:
                if run.seg_metrics is None:
                    run.seg_metrics = type(seg)()
                run.seg_metrics.merge(seg)
            if progress is not None:
                progress()
        pool.close()  # let the workers exit on their own (terminate() would leak their semaphores)
        pool.join()
    return run


def save_pictures(run: EvalRun, episodes: list[Episode], out_dir: Path) -> list[Path]:
    """One top-down PNG per pictured episode: grid, objects, path, final pose."""
    import cv2

    from ovnav.nav.generate import compile_scene, scene_grid
    from ovnav.scenes.labels import label_model
    from ovnav.scenes.topdown import draw_topdown

    by_id = {e.episode_id: e for e in episodes}
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for episode_id, traj in run.trajectories.items():
        episode = by_id[episode_id]
        model, data = compile_scene(episode.scene)
        grid, _ = scene_grid(episode.scene)
        picture = draw_topdown(grid, model, label_model(model, episode.scene), robot_xy_yaw=traj["final_pose"],
                               path_xy=traj["path_xy_m"], data=data)
        result = next(r for r in run.results if r.episode_id == episode_id)
        text = f"{episode.goal_text}: {'success' if result.success else 'failure'} spl {result.spl:.2f}"
        cv2.putText(picture, text, (5, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
        path = out_dir / f"{episode_id}.png"
        cv2.imwrite(str(path), cv2.cvtColor(picture, cv2.COLOR_RGB2BGR))
        written.append(path)
    return written
