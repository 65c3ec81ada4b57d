"""The pose in the episode's start frame (``ovnav.nav.episode_pose``, Habitat's GPS and compass): the frame change,
the first observed pose as origin, and the env's ``episode_pose`` after a 0.25 m move and a 30 degree turn."""

import math

import numpy as np

from ovnav.nav import episodes as episode_io
from ovnav.nav.env import EnvConfig, ObjectNavEnv
from ovnav.nav.episode_pose import EpisodePose, start_frame_pose
from ovnav.nav.generate import GenerateConfig, generate
from ovnav.sim.actions import FORWARD_STEP_M, TURN_STEP_DEG, Action


def test_start_frame_pose_is_ahead_and_left_of_the_start_heading():
    # started at (1, 2) facing +y: a point at (0, 4) lies 2 m ahead and 1 m to the left
    pose = start_frame_pose((1.0, 2.0, math.pi / 2), (0.0, 4.0, math.pi))
    np.testing.assert_allclose(pose, [2.0, 1.0, math.pi / 2], atol=1e-6)
    assert pose.dtype == np.float32
    # headings wrap to [-pi, pi): 170 degrees on from a start at 170 degrees is -20 degrees
    turned = start_frame_pose((0.0, 0.0, math.radians(170)), (0.0, 0.0, math.radians(-20)))
    np.testing.assert_allclose(turned[2], math.radians(170), atol=1e-6)
    back = start_frame_pose((0.0, 0.0, math.radians(-170)), (0.0, 0.0, math.radians(170)))
    np.testing.assert_allclose(back[2], math.radians(-20), atol=1e-6)


def test_the_first_observed_pose_is_the_origin_until_reset():
    pose = EpisodePose()
    np.testing.assert_array_equal(pose.observe(5.0, -3.0, 1.0), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(pose.observe(5.0 + math.cos(1.0), -3.0 + math.sin(1.0), 1.5), [1.0, 0.0, 0.5],
                               atol=1e-6)
    pose.reset()
    np.testing.assert_array_equal(pose.observe(7.0, 7.0, -2.0), [0.0, 0.0, 0.0])


def test_env_pose_after_a_forward_move_and_a_left_turn(tmp_path, embeddings):
    episodes = generate(["studio"], GenerateConfig(split="train", n=4, seed=3, min_distance_m=2.0))
    config = EnvConfig(episodes=str(episode_io.save(tmp_path / "studio.json", episodes, "train")),
                       image_size_px=(90, 160))
    env = ObjectNavEnv(config, goal_embeddings=embeddings)
    try:
        for seed in range(4):  # some start has room for a forward move
            obs, _ = env.reset(seed=seed)
            np.testing.assert_array_equal(obs["episode_pose"], [0.0, 0.0, 0.0])
            start = (obs["odom.x_m"], obs["odom.y_m"], obs["odom.yaw_rad"])
            obs, *_ = env.step(Action.MOVE_FORWARD)
            if not obs["bumped"]:
                break
        assert not obs["bumped"]
        forward, left, heading = obs["episode_pose"]
        assert abs(forward - FORWARD_STEP_M) < 0.01 and abs(left) < 0.01 and abs(heading) < math.radians(1)
        obs, *_ = env.step(Action.TURN_LEFT)
        assert abs(math.degrees(obs["episode_pose"][2]) - TURN_STEP_DEG) < 1.0
        now = (obs["odom.x_m"], obs["odom.y_m"], obs["odom.yaw_rad"])
        np.testing.assert_allclose(obs["episode_pose"], start_frame_pose(start, now), atol=1e-6)
        assert env.observation_space["episode_pose"].contains(obs["episode_pose"])
    finally:
        env.close()
