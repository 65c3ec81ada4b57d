"""The environment: Gymnasium's checker, seeded determinism, success radius, collisions, SPL, and a
shortest-path episode succeeding in a shipped scene."""

import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from ovnav.nav import episodes as episode_io
from ovnav.nav.env import EnvConfig, ObjectNavEnv
from ovnav.nav.generate import GenerateConfig, generate
from ovnav.nav.teachers import build_teacher
from ovnav.sim.actions import Action

SMALL = (90, 160)  # width, height: the ovon aspect at a sixteenth of the pixels


def _env(path, embeddings, episodes=None, **kwargs):
    config = EnvConfig(episodes=str(path), image_size_px=kwargs.pop("image_size_px", SMALL), **kwargs)
    return ObjectNavEnv(config, episodes=episodes, goal_embeddings=embeddings)


def test_gymnasium_env_checker(two_rooms_episodes, embeddings):
    env = _env(two_rooms_episodes[0], embeddings)
    try:
        check_env(env, skip_render_check=True)
        obs, info = env.reset(seed=0)
        assert obs["rgb"].shape == (160, 90, 3) and obs["goal_mask"].shape == (160, 90)
        assert obs["goal_embedding"].shape == (384,) and obs["prev_action"] == 0
        assert {"distance_to_goal_m", "success", "spl", "collisions", "episode_id"} <= set(info)
    finally:
        env.close()


def test_seeded_steps_are_deterministic(two_rooms_episodes, embeddings):
    actions = [Action.TURN_LEFT, Action.MOVE_FORWARD, Action.MOVE_FORWARD, Action.TURN_RIGHT, Action.MOVE_FORWARD]
    runs = []
    for _ in range(2):
        env = _env(two_rooms_episodes[0], embeddings)
        obs, info = env.reset(seed=5)
        trace = [(info["episode_id"], obs["rgb"].copy(), obs["goal_mask"].copy())]
        for a in actions:
            obs, reward, _, _, info = env.step(a)
            trace.append((reward, info["distance_to_goal_m"], env.privileged_state().pose, obs["rgb"].copy()))
        runs.append(trace)
        env.close()
    for a, b in zip(*runs):
        for x, y in zip(a, b):
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


def _single_viewpoint_episode(template, xy):
    gs = episode_io.GoalSet(template.scene, "vase", ("obj:vase:0",), (np.array([xy]),))
    return episode_io.Episode("radius", gs, "vase", (-1.5, -0.5), 0.0, 1.0, "val_unseen")


@pytest.mark.parametrize("offset_m, success", [(0.24, True), (0.26, False)])
def test_success_radius(two_rooms_episodes, embeddings, offset_m, success):
    episode = _single_viewpoint_episode(two_rooms_episodes[1][0], (-1.5 + offset_m, -0.5))
    env = _env(two_rooms_episodes[0], embeddings, episodes=[episode])
    try:
        env.reset(seed=0)
        _, reward, terminated, truncated, info = env.step(Action.STOP)
        assert terminated and not truncated
        assert info["success"] is success
        assert info["reward_terms"]["success"] == (5.0 if success else 0.0)
        assert info["spl"] == (1.0 if success else 0.0)  # no path: l_path 0 <= l_opt
    finally:
        env.close()


def test_blocked_forward_moves_are_collisions(two_rooms_episodes, embeddings):
    # start 0.25 m west of the divider's west face (x = -0.05), facing it: the next move is blocked
    gs = two_rooms_episodes[1][0].goal_set
    episode = episode_io.Episode("wall", gs, "vase", (-0.30, -0.5), 0.0, 4.0, "val_unseen")
    env = _env(two_rooms_episodes[0], embeddings, episodes=[episode])
    try:
        obs, _ = env.reset(seed=0)
        assert obs["bumped"] == 0
        collided, terms, bumped = [], [], []
        for a in [Action.MOVE_FORWARD, Action.MOVE_FORWARD, Action.TURN_LEFT, Action.MOVE_FORWARD]:
            obs, reward, _, _, info = env.step(a)
            collided.append(info["collided"])
            bumped.append(obs["bumped"])
            terms.append(info["reward_terms"])
            assert reward == pytest.approx(sum(info["reward_terms"].values()))
        assert collided[:3] == [True, True, False]  # a turn never counts
        assert bumped == [int(c) for c in collided]  # the policy's bump input is this step's collision
        assert info["collisions"] == sum(collided)
        assert [t["collision"] for t in terms[:3]] == [-0.003, -0.003, 0.0]
        assert env.privileged_state().pose[0] < -0.05 - 0.17 + 0.01  # the robot did not pass the wall
    finally:
        env.close()


def test_shortest_path_succeeds_in_a_shipped_scene(tmp_path, embeddings):
    episodes = generate(["studio"], GenerateConfig(split="train", n=1, seed=3, min_distance_m=2.0))
    path = episode_io.save(tmp_path / "studio.json", episodes, "train")
    env = _env(path, embeddings, teacher="shortest-path", image_size_px=None)
    try:
        obs, info = env.reset(seed=0)
        assert obs["rgb"].shape == (640, 360, 3)
        rewards = []
        while True:
            obs, reward, terminated, truncated, info = env.step(info["teacher_action"])
            rewards.append(reward)
            if terminated or truncated:
                break
        assert terminated and info["success"]
        l_opt = episode_io.load(path)[0].geodesic_distance_m  # as stored (4 decimals)
        assert info["spl"] == pytest.approx(min(1.0, l_opt / info["path_m"]))
        assert info["spl"] > 0.85 and info["collisions"] == 0
        assert rewards[-1] > 5.0 - 0.001 - 1e-9
    finally:
        env.close()


def test_random_teacher_is_seeded(two_rooms_episodes):
    a, b = build_teacher("random", seed=4), build_teacher("random", seed=4)
    assert [a.act(None) for _ in range(20)] == [b.act(None) for _ in range(20)]
    assert math.isfinite(two_rooms_episodes[1][0].geodesic_distance_m)


def test_loaded_scenes_are_kept_up_to_the_limit_and_reused(two_rooms, tmp_path, embeddings):
    """Episodes alternating between two scenes reuse the loaded worlds; a limit of 1 reloads each time."""
    episodes = (generate([str(two_rooms)], GenerateConfig(split="val_unseen", n=1, seed=0, min_distance_m=2.5))
                + generate(["studio"], GenerateConfig(split="train", n=1, seed=3, min_distance_m=2.0)))
    path = episode_io.save(tmp_path / "two_scenes.json", episodes, "train")
    for limit, distinct_worlds in ((2, 2), (1, 4)):
        env = _env(path, embeddings, episode_order="sequential", max_loaded_scenes=limit)
        try:
            worlds = []
            for i in range(4):
                obs, _ = env.reset(seed=i)
                worlds.append(env.world)
                assert env.episode.scene == episodes[i % 2].scene
                env.step(Action.TURN_LEFT)
            assert len({id(w) for w in worlds}) == distinct_worlds
        finally:
            env.close()


def _trace(env, actions):
    out = []
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs["rgb"].copy(), obs["goal_mask"].copy(), reward, terminated, truncated,
                    {k: v for k, v in info.items()}, env.world.odometry(), obs["episode_pose"].copy()))
        if terminated or truncated:
            break
    return out


def test_saved_state_continues_the_episode_exactly(two_rooms_episodes, embeddings, tmp_path):
    """An env rebuilt from ``get_state`` (through a weights-only checkpoint round trip, mid-episode,
    after collisions and with the expert's memory) gives the same frames, rewards and infos,
    teacher labels included."""
    from ovnav.learning import checkpoint as ckpt

    path = two_rooms_episodes[0]
    rng = np.random.default_rng(0)
    before = [Action(int(a)) for a in rng.choice([1, 1, 1, 2, 3], size=12)]
    after = [Action(int(a)) for a in rng.choice([1, 1, 2, 3], size=15)]
    original = _env(path, embeddings, teacher="expert")
    restored = _env(path, embeddings, teacher="expert")
    try:
        original.reset(seed=3)
        _trace(original, before)
        assert original._steps == 12
        ckpt.write_atomic({"env": ckpt.to_safe(original.get_state())}, tmp_path / "state.pt")
        expected = _trace(original, after)
        restored.reset(seed=99, options={"episode_index": 5})  # elsewhere: set_state must move it back
        restored.set_state(ckpt.from_safe(ckpt.read_checkpoint(tmp_path / "state.pt")["env"]))
        got = _trace(restored, after)
        assert len(got) == len(expected) == len(after)
        assert expected[-1][5]["collisions"] > 0 and original.teacher.explored.any()
        for e, g in zip(expected, got):
            for x, y in zip(e[:5], g[:5]):
                np.testing.assert_array_equal(x, y)
            assert e[5] == g[5] and e[6] == g[6]
            np.testing.assert_array_equal(e[7], g[7])  # the start frame came back with the state
        next_original, _ = original.reset()
        next_restored, _ = restored.reset()  # the env's generator continued too: same next episode
        assert original.episode.episode_id == restored.episode.episode_id
        np.testing.assert_array_equal(next_original["rgb"], next_restored["rgb"])
    finally:
        original.close()
        restored.close()


def test_info_tracks_first_sight_of_the_goal_and_the_closest_approach(two_rooms_episodes, embeddings):
    """``goal_first_seen_step`` is the first step whose goal mask covers ``SIGHTED_FRACTION`` of the
    frame (None before), ``closest_distance_m`` the least ``distance_to_goal_m`` so far."""
    from ovnav.nav.teachers import SIGHTED_FRACTION

    env = _env(two_rooms_episodes[0], embeddings, teacher="shortest-path")
    try:
        obs, info = env.reset(seed=1)
        fractions, distances = [], []
        while True:
            fractions.append(float(obs["goal_mask"].mean()))
            distances.append(info["distance_to_goal_m"])
            seen = [i for i, f in enumerate(fractions) if f >= SIGHTED_FRACTION]
            assert info["goal_first_seen_step"] == (seen[0] if seen else None)
            assert info["closest_distance_m"] == pytest.approx(min(distances))
            obs, _, terminated, truncated, info = env.step(info["teacher_action"])
            if terminated or truncated:
                break
        assert info["success"] and info["goal_first_seen_step"] is not None
    finally:
        env.close()


def test_depth_gives_the_goal_distance_and_a_forward_move_shortens_it(two_rooms_episodes, embeddings):
    """The observation's ``depth_m`` is metric: facing the vase (a 0.15 m radius cylinder at x = 2.4), the goal
    depth is the distance from the camera to its near side, and a 0.25 m forward move takes 0.25 m off it."""
    import mujoco

    from ovnav.policy.goal_depth import goal_depth_m

    template = two_rooms_episodes[1][0]
    gs = episode_io.GoalSet(template.scene, "vase", ("obj:vase:0",), (np.array([[1.8, -1.5]]),))
    episode = episode_io.Episode("facing", gs, "vase", (1.0, -1.5), 0.0, 0.8, "val_unseen")
    env = _env(two_rooms_episodes[0], embeddings, episodes=[episode])
    try:
        obs, _ = env.reset(seed=0)
        assert obs["depth_m"].shape == obs["goal_mask"].shape and obs["depth_m"].dtype == np.float32
        world = env.world
        camera_x_m = world.data.cam_xpos[mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_CAMERA,
                                                           world.camera_name)][0]
        near_m = float(goal_depth_m(obs["depth_m"], obs["goal_mask"])[0])
        assert near_m == pytest.approx(2.25 - camera_x_m, abs=0.03)
        obs, *_ = env.step(Action.MOVE_FORWARD)
        assert float(goal_depth_m(obs["depth_m"], obs["goal_mask"])[0]) == pytest.approx(near_m - 0.25, abs=0.03)
    finally:
        env.close()


def test_visit_codes_follow_the_odometry_keys(tmp_path, embeddings):
    from ovnav.nav.visits import VisitMemory

    episodes = generate(["studio"], GenerateConfig(split="train", n=1, seed=3, min_distance_m=2.0))
    env = _env(episode_io.save(tmp_path / "studio.json", episodes, "train"), embeddings, teacher="random")
    memory = VisitMemory()
    try:
        obs, info = env.reset(seed=0)
        codes, expected = [], []
        for _ in range(80):
            assert (obs["odom.x_m"], obs["odom.y_m"], obs["odom.yaw_rad"]) == env.privileged_state().pose
            codes.append(obs["visits"])
            expected.append(memory.observe(obs["odom.x_m"], obs["odom.y_m"], obs["odom.yaw_rad"]))
            action = info["teacher_action"] if info["teacher_action"] != Action.STOP else Action.TURN_LEFT
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        assert codes == expected and codes[0] == 0 and any(codes)  # a random walk comes back
    finally:
        env.close()
