"""Drifting wheel odometry in the env (``EnvConfig.odometry_noise``): the odom keys report it, actions run closed
loop on it, an episode's drift depends only on its seed, and ``--odometry-noise`` parses or names the bad value."""

import math

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.nav.env import EnvConfig, ObjectNavEnv
from ovnav.sim.actions import Action
from ovnav.sim.odometry import OdometryNoise, parse_noise

SMALL = (45, 80)
NOISE = OdometryNoise(slip_std=0.03, noise_std=0.05)
ACTIONS = [Action.MOVE_FORWARD, Action.TURN_LEFT, Action.MOVE_FORWARD, Action.MOVE_FORWARD, Action.TURN_RIGHT]


def _env(two_rooms_episodes, embeddings, noise):
    path, episodes = two_rooms_episodes
    config = EnvConfig(episodes=str(path), image_size_px=SMALL, odometry_noise=noise)
    return ObjectNavEnv(config, episodes=episodes, goal_embeddings=embeddings)


def _odom(obs) -> tuple[float, float, float]:
    return float(obs["odom.x_m"]), float(obs["odom.y_m"]), float(obs["odom.yaw_rad"])


def _trace(env, seed: int, episode_index: int = 0) -> list[tuple]:
    """(odometry pose, true pose) after the reset and after each of ``ACTIONS``."""
    obs, _ = env.reset(seed=seed, options={"episode_index": episode_index})
    trace = [(_odom(obs), env.privileged_state().pose)]
    for action in ACTIONS:
        obs, *_ = env.step(action)
        trace.append((_odom(obs), env.privileged_state().pose))
    return trace


def _flat(trace: list[tuple]) -> np.ndarray:
    return np.array([[*odom, *pose] for odom, pose in trace], np.float64)


def test_without_noise_the_odom_keys_are_the_true_pose(two_rooms_episodes, embeddings):
    env = _env(two_rooms_episodes, embeddings, None)
    try:
        for odom, pose in _trace(env, seed=1):
            assert odom == tuple(float(v) for v in pose)
    finally:
        env.close()


def test_noisy_odometry_starts_exact_then_drifts_and_drives_the_moves(two_rooms_episodes, embeddings):
    env = _env(two_rooms_episodes, embeddings, NOISE)
    try:
        trace = _trace(env, seed=1)
    finally:
        env.close()
    (odom0, pose0), (odom1, pose1) = trace[0], trace[1]
    np.testing.assert_allclose(odom0, pose0, atol=1e-9)
    believed_m = math.hypot(odom1[0] - odom0[0], odom1[1] - odom0[1])
    travelled_m = math.hypot(pose1[0] - pose0[0], pose1[1] - pose0[1])
    assert believed_m == pytest.approx(0.25, abs=0.01)  # closed loop on the odometry: it believes the 0.25 m move
    errors_m = [math.hypot(o[0] - p[0], o[1] - p[1]) for o, p in trace[1:]]
    assert max(errors_m) > 0.003 and abs(travelled_m - believed_m) > 1e-4


def test_an_episodes_drift_depends_only_on_its_seed(two_rooms_episodes, embeddings):
    first = _env(two_rooms_episodes, embeddings, NOISE)
    second = _env(two_rooms_episodes, embeddings, NOISE)
    try:
        _trace(second, seed=9, episode_index=1)
        alone, after_another = _trace(first, seed=4), _trace(second, seed=4)
        other_seed = _trace(first, seed=5)
    finally:
        first.close()
        second.close()
    np.testing.assert_array_equal(_flat(alone), _flat(after_another))
    assert [o for o, _ in alone] != [o for o, _ in other_seed]


def test_parse_noise():
    assert parse_noise("none") is None
    assert parse_noise("0.02,0.05") == OdometryNoise(slip_std=0.02, noise_std=0.05)
    for bad in ("0.02", "-0.01,0.05", "a,b", "0.02,nan"):
        with pytest.raises(UserError, match="odometry noise"):
            parse_noise(bad)
