"""The vectorised env: 2 spawned workers, batched observations, auto reset, restart of a killed worker,
the workers' episodes saved and continued."""

import os
import signal

import numpy as np

from ovnav.nav.env import EnvConfig
from ovnav.nav.vector_env import VectorObjectNavEnv, teacher_actions


def test_two_workers_batch_autoreset_and_restart(two_rooms_episodes, embeddings):
    config = EnvConfig(episodes=str(two_rooms_episodes[0]), image_size_px=(90, 160), teacher="shortest-path")
    envs = VectorObjectNavEnv(config, n_envs=2, seed=0, goal_embeddings=embeddings)
    try:
        obs, infos = envs.reset()
        assert obs["rgb"].shape == (2, 160, 90, 3) and obs["rgb"].dtype == np.uint8
        assert obs["goal_mask"].shape == (2, 160, 90) and obs["goal_embedding"].shape == (2, 384)
        assert obs["prev_action"].tolist() == [0, 0] and obs["goal_text"].shape == (2,)
        labels = teacher_actions(infos)
        assert labels.shape == (2,) and (labels >= 0).all()
        # STOP ends both episodes at once; the workers reset by themselves
        obs, rewards, terminated, truncated, infos = envs.step([0, 0])
        assert terminated.all() and not truncated.any()
        assert all("final_info" in i and i["step"] == 0 for i in infos)
        assert obs["prev_action"].tolist() == [0, 0]
        obs, rewards, terminated, truncated, infos = envs.step(teacher_actions(infos))
        assert [i["step"] for i in infos] == [1, 1]

        dead = envs.worker_pids[1]
        os.kill(dead, signal.SIGKILL)
        obs, rewards, terminated, truncated, infos = envs.step(teacher_actions(infos))
        assert truncated.tolist() == [False, True]
        assert "worker_restarted" in infos[1] and "worker_restarted" not in infos[0]
        assert infos[0]["step"] == 2 and infos[1]["step"] == 0  # env 0 went on, env 1 started afresh
        assert envs.worker_pids[1] != dead and len(envs.restart_log) == 1
        obs, rewards, terminated, truncated, infos = envs.step(teacher_actions(infos))
        assert [i["step"] for i in infos] == [3, 1]

        saved = envs.get_state()  # the workers' episodes in flight, continued exactly after set_state
        runs = []
        for _ in range(2):
            trace = []
            for actions in ([1, 1], [2, 3], [1, 1]):
                o, r, _, _, step_infos = envs.step(actions)
                trace.append((o["rgb"], r, teacher_actions(step_infos), [i["step"] for i in step_infos]))
            runs.append(trace)
            envs.set_state(saved)
        for a, b in zip(*runs):
            for x, y in zip(a, b):
                np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
        assert runs[0][-1][3] == [6, 4]
    finally:
        envs.close()
    assert envs.alive_workers == 0


def test_wrapper_runs_inside_the_workers(two_rooms_episodes, embeddings):
    """``wrap`` reaches each worker: a lighting augmentation there changes the frames the main process gets."""
    import functools

    from ovnav.perception.predicted_masks import wrap_env

    config = EnvConfig(episodes=str(two_rooms_episodes[0]), image_size_px=(90, 160))
    frames = {}
    for name, wrap in (("plain", None), ("lit", functools.partial(wrap_env, segmenter=None, lighting_seed=0))):
        envs = VectorObjectNavEnv(config, n_envs=1, seed=0, goal_embeddings=embeddings, wrap=wrap)
        try:
            obs, _ = envs.reset(seed=0)
            frames[name] = obs["rgb"][0].astype(int)
        finally:
            envs.close()
    assert frames["plain"].shape == frames["lit"].shape
    assert np.abs(frames["plain"] - frames["lit"]).mean() > 0.1  # the same render, relit (seed 0)
