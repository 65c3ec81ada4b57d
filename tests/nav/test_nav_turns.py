"""The turn code (``ovnav.nav.turns``): how many turns since the robot last moved forward, from the actions alone;
the simulator's ``turns`` observation is that code."""

import pytest

from ovnav.nav import episodes as episode_io
from ovnav.nav.env import EnvConfig, ObjectNavEnv
from ovnav.nav.generate import GenerateConfig, generate
from ovnav.nav.turns import CODES, TurnCount, turn_code
from ovnav.sim.actions import Action, prev_action_token

START, FORWARD, LEFT, RIGHT = 0, 2, 3, 4  # previous-action tokens


def test_turn_code_buckets():
    assert [turn_code(n) for n in range(20)] == [0, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4, 5, 5, 5, 5, 5, 5, 6, 6]
    assert turn_code(500) == CODES - 1 == 6
    with pytest.raises(ValueError, match="turns must be >= 0"):
        turn_code(-1)


def test_forward_moves_reset_the_count_and_blocked_ones_keep_it():
    count = TurnCount()
    steps = [(START, 0), (LEFT, 0), (RIGHT, 0), (LEFT, 0), (FORWARD, 1), (LEFT, 0), (LEFT, 0), (FORWARD, 0),
             (LEFT, 0)]
    assert [count.observe(p, b) for p, b in steps] == [0, 1, 1, 2, 2, 2, 2, 0, 1]  # 5 turns before the move
    assert count.turns == 1
    assert [count.observe(LEFT, 0) for _ in range(12)][-1] == 5  # 13 turns: more than a full circle
    assert count.observe(START, 0) == 0  # a new episode


def test_the_simulators_turn_codes(tmp_path):
    episodes = generate(["studio"], GenerateConfig(split="train", n=1, seed=3, min_distance_m=2.0))
    path = episode_io.save(tmp_path / "studio.json", episodes, "train")
    config = EnvConfig(episodes=str(path), image_size_px=(90, 160))
    env, restored = ObjectNavEnv(config), ObjectNavEnv(config)
    try:
        obs, _ = env.reset(seed=0)
        codes, count, bumps = [obs["turns"]], TurnCount(), 0
        expected = [count.observe(START, 0)]
        for action in [Action.TURN_LEFT] * 11 + [Action.MOVE_FORWARD] * 30 + [Action.TURN_RIGHT] * 2:
            if len(codes) == 12:
                saved = env.get_state()
            obs, *_ = env.step(action)
            codes.append(obs["turns"])
            expected.append(count.observe(prev_action_token(action), obs["bumped"]))
            bumps += obs["bumped"]
        assert codes[:12] == [0, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4]
        assert codes == expected
        assert codes[12:] == [0] * 30 + [1, 1] and bumps > 0  # driving on ends at a wall: no turn, nothing counted

        restored.reset(seed=0)
        restored.set_state(saved)  # after 11 turns: one more is a full circle
        assert restored.step(Action.TURN_LEFT)[0]["turns"] == 5
    finally:
        env.close()
        restored.close()
