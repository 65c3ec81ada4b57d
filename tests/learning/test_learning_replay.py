"""DAgger's aggregated replay: what it keeps, how it samples, and that it speeds up imitation;
and the PPO term skipping steps the teacher drove."""

import pytest
import torch

from learning_toys import CorridorVecEnv, MLPAgent
from ovnav.learning import distributed as D
from ovnav.learning.config import TrainConfig
from ovnav.learning.replay import DaggerReplay
from ovnav.learning.rollout import RolloutStorage
from ovnav.learning.run_log import read_metrics
from ovnav.learning.trainer import Trainer

SOLO = D.DistContext(rank=0, world_size=1, local_rank=0, device=torch.device("cpu"))


def _storage(episode_steps: list[list[int]], teacher: list[list[int]], tag: float = 0.0) -> RolloutStorage:
    """Env n's step t carries x = tag + 100 n + t, so a sampled step says where it came from."""
    steps, envs = len(episode_steps[0]), len(episode_steps)
    storage = RolloutStorage(steps, envs)
    for t in range(steps):
        storage.insert(
            {"x": tag + torch.arange(envs, dtype=torch.float32).unsqueeze(1) * 100 + t},
            torch.tensor([episode_steps[n][t] for n in range(envs)]),
            torch.zeros(envs), torch.zeros(envs), torch.zeros(envs), torch.zeros(envs),
            torch.zeros(envs, dtype=torch.bool), torch.tensor([teacher[n][t] for n in range(envs)]),
        )
    return storage


def test_replay_keeps_labelled_chunks_in_episode_order_and_evicts_the_oldest():
    replay = DaggerReplay(capacity_steps=8)
    # env 0: an episode's tail (steps 7, 8), then a new one; env 1: unlabelled throughout
    storage = _storage([[7, 8, 0, 1, 2, 3], [0, 1, 2, 3, 4, 5]], [[1, 2, 0, 0, -1, 3], [-1] * 6])
    assert replay.add_rollout(storage, context_length=100) == 6
    assert [(c.first_step, c.length) for c in replay.chunks] == [(7, 2), (0, 4)]
    assert replay.chunks[1].inputs["x"].flatten().tolist() == [2.0, 3.0, 4.0, 5.0]
    assert replay.chunks[1].teacher_actions.tolist() == [0, 0, -1, 3]
    replay.add_rollout(_storage([[4, 5, 6, 7, 8, 9], [0] * 6], [[2] * 6, [-1] * 6], tag=1000.0), 100)
    assert [c.first_step for c in replay.chunks] == [4]  # the two older chunks were evicted
    assert replay.num_steps == 6


def test_replay_sample_pads_and_keeps_true_positions_without_shuffling():
    replay = DaggerReplay(capacity_steps=100)
    replay.add_rollout(_storage([[7, 8, 0, 1, 2, 3]], [[1, 2, 0, 0, -1, 3]]), context_length=100)
    batch = replay.sample(100, 500, shuffle_position_ids=False, generator=torch.Generator().manual_seed(0))
    short, long = sorted(range(2), key=lambda b: int(batch.valid[b].sum()))
    assert batch.valid[short].tolist() == [True, True, False, False]
    assert batch.position_ids[short].tolist() == [7, 8, 0, 0]
    assert batch.position_ids[long].tolist() == [0, 1, 2, 3]
    assert batch.teacher_actions[short].tolist() == [1, 2, -1, -1]
    assert batch.inputs["x"][long].flatten().tolist() == [2.0, 3.0, 4.0, 5.0]
    one = replay.sample(1, 500, True, torch.Generator().manual_seed(0))
    assert one.valid.shape[0] == 1 and int(one.position_ids.max()) <= 499


def _imitation_loss(agent: MLPAgent) -> float:
    logits, _, _ = agent.forward_chunks({"state": torch.eye(5)}, None, None)
    return float(torch.nn.functional.cross_entropy(logits, torch.tensor([0, 1, 1, 1, 1])).detach())


def _train(tmp, **kw) -> Trainer:
    config = TrainConfig(**{**dict(algo="dagger", num_envs=4, rollout_steps=16, total_steps=4 * 16 * 4, lr=3e-3,
                                   checkpoint_every=10, seed=3, entropy_coef=0.0), **kw})
    env = CorridorVecEnv(config.num_envs, seed=10)
    trainer = Trainer(config, MLPAgent(obs_dim=env.max_d + 1, seed=0), env, tmp, SOLO, progress=False)
    trainer.train()
    return trainer


def test_replay_minibatches_lower_the_imitation_loss_faster(tmp_path):
    plain = _imitation_loss(_train(tmp_path / "plain").agent)
    trainer = _train(tmp_path / "replay", dagger_replay_steps=10_000, dagger_replay_minibatches=4)
    assert _imitation_loss(trainer.agent) < 0.85 * plain
    m = read_metrics(tmp_path / "replay")
    assert m["replay/steps"] == [64.0, 128.0, 192.0, 256.0]  # every corridor step is labelled
    assert all(x > 0 for x in m["replay/dagger_loss"])


def test_stop_weight_makes_the_rare_stop_label_likelier(tmp_path):
    """The corridor teacher says STOP on one step of each episode; weighting it 5x must raise
    pi(STOP | at the goal) after the same updates, and ``label_weight`` is exactly 5 there, 1 elsewhere."""
    from ovnav.learning.update import label_weight

    weights = label_weight(TrainConfig(dagger_stop_weight=5.0), torch.tensor([0, 1, 2, 3, 0]))
    assert weights.tolist() == [5.0, 1.0, 1.0, 1.0, 5.0]

    def p_stop_at_goal(agent: MLPAgent) -> float:
        logits, _, _ = agent.forward_chunks({"state": torch.eye(5)}, None, None)
        return float(torch.softmax(logits[0].detach(), -1)[0])

    kw = dict(dagger_replay_steps=10_000, dagger_replay_minibatches=4)
    plain = _train(tmp_path / "plain", **kw)
    weighted = _train(tmp_path / "weighted", dagger_stop_weight=5.0, **kw)
    assert p_stop_at_goal(weighted.agent) > p_stop_at_goal(plain.agent) + 0.05  # 0.42 against 0.31


def test_ppo_term_skips_the_steps_the_teacher_drove(tmp_path):
    """beta 1 for the first update: every executed action is the teacher's, so PPO has nothing to learn."""
    _train(tmp_path, algo="ppo", total_steps=4 * 16 * 2, teacher_drive_prob=1.0, teacher_drive_steps=4 * 16 * 2)
    m = read_metrics(tmp_path)
    assert m["loss/ppo_actor"][0] == 0.0
    assert m["loss/ppo_actor"][1] != 0.0


class _Killed(Exception):
    pass


def test_resume_keeps_the_replay_and_equals_an_uninterrupted_run(tmp_path):
    kw = dict(algo="dagger", num_envs=4, rollout_steps=16, total_steps=4 * 16 * 4, lr=3e-3, checkpoint_every=2,
              seed=3, dagger_replay_steps=10_000, dagger_replay_minibatches=2)

    def trainer(run_dir, resume=False, on_update=None) -> Trainer:
        env = CorridorVecEnv(4, seed=10)
        return Trainer(TrainConfig(**kw), MLPAgent(obs_dim=env.max_d + 1, seed=0), env, run_dir, SOLO,
                       resume=resume, progress=False, on_update=on_update)

    straight = trainer(tmp_path / "a")
    straight.train()

    def die_at_three(info):
        if info["update"] == 3:
            raise _Killed

    with pytest.raises(_Killed):
        trainer(tmp_path / "b", on_update=die_at_three).train()
    resumed = trainer(tmp_path / "b", resume=True)
    assert resumed.notes == [] and resumed.replay.num_steps == 2 * 64
    resumed.train()
    for a, b in zip(straight.agent.network.parameters(), resumed.agent.network.parameters()):
        torch.testing.assert_close(a, b, rtol=0, atol=0)
    (tmp_path / "b" / "replay-rank0.pt").unlink()
    assert "it starts empty" in trainer(tmp_path / "b", resume=True).notes[0]
