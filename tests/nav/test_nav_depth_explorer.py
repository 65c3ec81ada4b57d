"""The depth explorer in the simulator: its map of the two-room scene matches the scene's obstacles, and a checkpoint
with ``explore_until_seen`` lets it drive until the goal is first seen, then acts itself."""

import json

import numpy as np
import pytest

from ovnav.cli import main
from ovnav.sim.actions import Action


@pytest.fixture
def turner(tmp_path):
    """A tiny checkpoint that only ever turns left, with the depth explorer switched on by ``platform policy
    stop-offset --explore on`` (and no arrival STOP)."""
    import torch

    from ovnav.hal.policies import takes_depth
    from ovnav.policy.checkpoint import save_checkpoint
    from ovnav.policy.model import build_policy

    torch.manual_seed(0)
    network = build_policy("tiny")
    with torch.no_grad():
        network.actor.weight.zero_()
        network.actor.bias.copy_(torch.tensor([0.0, 0.0, 1.0, 0.0]))
    base = save_checkpoint(tmp_path / "base", network)
    assert not takes_depth(str(base))
    path = tmp_path / "turner"
    assert main(["policy", "stop-offset", str(base), "--offset", "0", "--explore", "on", "--out", str(path)]) == 0
    assert json.loads((path / "config.json").read_text())["explore_until_seen"] is True
    assert takes_depth(str(path))
    assert main(["policy", "stop-offset", str(path), "--offset", "0", "--out", str(tmp_path / "kept")]) == 0
    assert json.loads((tmp_path / "kept" / "config.json").read_text())["explore_until_seen"] is True
    assert main(["policy", "stop-offset", str(path), "--offset", "0", "--explore", "off", "--out",
                 str(tmp_path / "off")]) == 0
    assert json.loads((tmp_path / "off" / "config.json").read_text())["explore_until_seen"] is False
    return path


def test_the_explorer_drives_until_the_goal_is_seen_then_the_network_acts(two_rooms_episodes, turner):
    from ovnav.nav.env import EnvConfig, ObjectNavEnv
    from ovnav.policy.depth_explorer import BLOCKED, CELL_M, FREE
    from ovnav.policy.navigator import NavigationPolicy

    path, episodes = two_rooms_episodes
    env = ObjectNavEnv(EnvConfig(episodes=str(path), image_size_px=(90, 160), max_steps=150))
    policy = NavigationPolicy(turner)
    try:
        obs, info = env.reset(seed=0, options={"episode_id": episodes[0].episode_id})
        policy.reset(0)
        actions, first_seen, done = [], None, False
        while not done:
            actions.append(policy.act(obs))
            if first_seen is None and policy._goal_memory.cells.size:
                first_seen = len(actions) - 1
            obs, _, terminated, truncated, info = env.step(actions[-1])
            done = terminated or truncated
        grid = env.privileged_state().grid
    finally:
        env.close()
    assert first_seen is not None and first_seen > 0
    explored = actions[:first_seen]
    assert explored.count(Action.MOVE_FORWARD) >= 4  # the turner alone never moves
    assert set(actions[first_seen + 1:]) == {Action.TURN_LEFT}  # the network's own from the sighting on
    assert info["goal_first_seen_step"] is not None
    # every blocked cell of the explorer's map lies on or next to an obstacle of the scene (odometry is exact here)
    explorer = policy._explorer
    ox, oy = explorer.origin_m
    rows, cols = np.nonzero(explorer.grid == BLOCKED)
    assert len(rows) >= 20
    xs = ox + (cols - explorer.grid.shape[1] // 2 + 0.5) * CELL_M
    ys = oy + (rows - explorer.grid.shape[0] // 2 + 0.5) * CELL_M
    near_obstacle = 0
    for x, y in zip(xs, ys):
        r, c = grid.world_to_cell(x, y)
        k = int(np.ceil(0.15 / grid.resolution_m))
        patch = grid.free[max(0, r - k):r + k + 1, max(0, c - k):c + k + 1]
        near_obstacle += bool((~patch).any())
    assert near_obstacle / len(rows) >= 0.98
    # and the free cells it mapped are free in the scene
    rows, cols = np.nonzero(explorer.grid == FREE)
    xs = ox + (cols - explorer.grid.shape[1] // 2 + 0.5) * CELL_M
    ys = oy + (rows - explorer.grid.shape[0] // 2 + 0.5) * CELL_M
    truly_free = [grid.free[grid.world_to_cell(x, y)] for x, y in zip(xs, ys)]
    assert np.mean(truly_free) >= 0.99


def test_stop_margins_are_refused_while_the_explorer_overrides_the_networks_stops(two_rooms_episodes, turner, capsys):
    path, _ = two_rooms_episodes
    assert main(["eval", "--policy", str(turner), "--episodes", str(path), "--n", "1", "--max-steps", "5",
                 "--stop-margins", "--pictures", "0", "--quiet"]) == 2
    assert "--explore off" in capsys.readouterr().err


def test_with_the_approach_a_network_that_only_turns_reaches_the_vase(two_rooms_episodes, turner, tmp_path):
    from ovnav.nav.env import EnvConfig, ObjectNavEnv
    from ovnav.policy.navigator import NavigationPolicy

    path, episodes = two_rooms_episodes
    results = {}
    for approach in ("off", "on"):
        checkpoint = tmp_path / f"approach_{approach}"
        assert main(["policy", "stop-offset", str(turner), "--offset", "0", "--approach", approach,
                     "--arrival-stop-m", "1", "--out", str(checkpoint)]) == 0
        policy = NavigationPolicy(checkpoint)
        assert policy.approach_seen_goal == (approach == "on")
        assert not NavigationPolicy(checkpoint, predicted_masks=True).approach_seen_goal  # off on a segmenter's masks
        env = ObjectNavEnv(EnvConfig(episodes=str(path), image_size_px=(90, 160), max_steps=200))
        try:
            obs, info = env.reset(seed=0, options={"episode_id": episodes[0].episode_id})
            policy.reset(0)
            done = False
            while not done:
                obs, _, terminated, truncated, info = env.step(policy.act(obs))
                done = terminated or truncated
        finally:
            env.close()
        results[approach] = bool(info["success"])
    # the explorer finds the vase either way; only the approach drives to it, and the arrival STOP ends it there
    assert results == {"off": False, "on": True}
