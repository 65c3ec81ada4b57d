"""The training loop on a toy corridor: DAgger learns, every algorithm runs, resume is exact,
checkpoints are atomic, two gloo ranks keep identical parameters, and a signal to one rank stops
both inside the rollout with a checkpoint of the state it started from."""

import os
import signal
import socket
from pathlib import Path

import pytest
import torch
import torch.multiprocessing as mp

from learning_toys import CorridorVecEnv, MLPAgent
from ovnav.errors import UserError
from ovnav.learning import checkpoint as ckpt
from ovnav.learning import distributed as D
from ovnav.learning.config import ALGOS, TrainConfig
from ovnav.learning.run_log import read_metrics
from ovnav.learning.trainer import Trainer

SOLO = D.DistContext(rank=0, world_size=1, local_rank=0, device=torch.device("cpu"))


def _config(**kw) -> TrainConfig:
    base = dict(num_envs=4, rollout_steps=16, total_steps=4 * 16 * 6, lr=3e-3, checkpoint_every=2, seed=3)
    return TrainConfig(**{**base, **kw})


def _trainer(tmp: Path, config: TrainConfig, resume=False, on_update=None, ctx=SOLO) -> Trainer:
    env = CorridorVecEnv(config.num_envs, seed=10 + ctx.rank)
    agent = MLPAgent(obs_dim=env.max_d + 1, seed=0)
    return Trainer(config, agent, env, tmp, ctx, resume=resume, progress=False, on_update=on_update)


def _imitation_loss(agent: MLPAgent) -> float:
    states = torch.eye(5)
    teacher = torch.tensor([0, 1, 1, 1, 1])
    logits, _, _ = agent.forward_chunks({"state": states}, None, None)
    return float(torch.nn.functional.cross_entropy(logits, teacher).detach())


def test_dagger_lowers_imitation_loss_and_raises_train_success(tmp_path):
    config = _config(algo="dagger", total_steps=4 * 16 * 25, lr=1e-2, entropy_coef=0.0)
    trainer = _trainer(tmp_path, config)
    before = _imitation_loss(trainer.agent)
    trainer.train()
    after = _imitation_loss(trainer.agent)
    assert after < 0.5 * before
    sr = read_metrics(tmp_path)["train/success"]
    assert sr[-1] > 0.6 and sr[-1] > sr[1] + 0.3, sr
    assert (tmp_path / "checkpoint.pt").exists() and (tmp_path / "tb").is_dir()


@pytest.mark.parametrize("algo", ALGOS)
def test_every_algorithm_trains_and_logs_its_terms(tmp_path, algo):
    config = _config(algo=algo, total_steps=4 * 16 * 2, switch_start_steps=32, switch_end_steps=96,
                     dagrl_switch_steps=64, dagrl_critic_warmup_updates=1)
    _trainer(tmp_path, config).train()
    m = read_metrics(tmp_path)
    assert m["update"] == [1.0, 2.0]
    for key in ("loss/value", "loss/ppo_actor", "loss/dagger", "loss/seg", "entropy", "lambda", "lr",
                "train/success", "train/spl", "train/collisions", "steps_per_s", "entropy_ema"):
        assert key in m, key
    assert m["lr"][1] < m["lr"][0]  # linear decay
    shares = [m[f"time/{k}_share"] for k in ("env", "inference", "update")]
    for update in range(2):  # where each update's wall time went: parts of a whole
        assert all(0.0 < s[update] < 1.0 for s in shares) and sum(s[update] for s in shares) <= 1.0 + 1e-6


def _params(trainer: Trainer) -> torch.Tensor:
    return torch.cat([p.detach().flatten() for p in trainer.agent.network.parameters()])


class _Killed(Exception):
    pass


def test_resume_after_kill_equals_uninterrupted_run(tmp_path):
    config = _config(algo="ealm", total_steps=4 * 16 * 4)
    straight = _trainer(tmp_path / "a", config)
    straight.train()

    def die_after_two(info):
        if info["update"] == 3:  # update 3 is lost, the checkpoint of update 2 survives
            raise _Killed

    with pytest.raises(_Killed):
        _trainer(tmp_path / "b", config, on_update=die_after_two).train()
    assert ckpt.read_checkpoint(tmp_path / "b" / "checkpoint.pt")["counters"]["update"] == 2
    resumed = _trainer(tmp_path / "b", config, resume=True)
    assert resumed.notes == []
    resumed.train()
    torch.testing.assert_close(_params(resumed), _params(straight), rtol=0, atol=0)
    assert resumed.mixer.entropy_ema == straight.mixer.entropy_ema
    assert read_metrics(tmp_path / "b")["update"] == [1.0, 2.0, 3.0, 4.0]


def test_checkpoint_write_is_atomic(tmp_path):
    path = tmp_path / "checkpoint.pt"
    ckpt.write_atomic({"x": torch.ones(3)}, path)

    class Unpicklable:
        def __reduce__(self):
            raise RuntimeError("disk full halfway")

    with pytest.raises(RuntimeError):
        ckpt.write_atomic({"x": torch.zeros(10_000), "bad": Unpicklable()}, path)
    assert torch.equal(ckpt.read_checkpoint(path)["x"], torch.ones(3))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint.pt"]
    path.write_bytes(path.read_bytes()[:20])
    with pytest.raises(UserError, match="not a readable training checkpoint"):
        ckpt.read_checkpoint(path)


def _join_gloo(rank: int, world: int, port: int) -> D.DistContext:
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), RANK=str(rank), WORLD_SIZE=str(world),
                      LOCAL_RANK=str(rank))
    torch.set_num_threads(1)
    return D.init_distributed("cpu")


def _spawn_two_ranks(rank_main, out_dir: Path) -> None:
    """Run ``rank_main(rank, 2, port, out_dir)`` in two processes joined over gloo on a free port."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    mp.spawn(rank_main, args=(2, port, str(out_dir)), nprocs=2, join=True)


def _rank_main(rank: int, world: int, port: int, out_dir: str) -> None:
    ctx = _join_gloo(rank, world, port)
    # dagrl: a DAgger update, then a critic-only update (the actor gets zero gradients, not none)
    config = _config(algo="dagrl", total_steps=2 * 4 * 16 * 2, dagrl_switch_steps=1, dagrl_critic_warmup_updates=1)
    trainer = _trainer(Path(out_dir), config, ctx=ctx)
    trainer.train()
    torch.save(_params(trainer), Path(out_dir) / f"params{rank}.pt")
    D.shutdown(ctx)


def test_two_gloo_ranks_keep_identical_parameters(tmp_path):
    _spawn_two_ranks(_rank_main, tmp_path)
    p0, p1 = torch.load(tmp_path / "params0.pt"), torch.load(tmp_path / "params1.pt")
    torch.testing.assert_close(p0, p1, rtol=0, atol=0)
    initial = _params(_trainer(tmp_path / "fresh", _config()))
    assert not torch.equal(p0, initial)
    assert read_metrics(tmp_path)["critic_only"] == [0.0, 1.0]
    assert ckpt.read_checkpoint(tmp_path / "checkpoint.pt")["counters"]["world_size"] == 2


class _SignalledCorridor(CorridorVecEnv):
    """Sends its own process SIGTERM at batched step ``signal_at_step`` (counting from 1)."""

    def __init__(self, num_envs: int, seed: int, signal_at_step: int | None):
        super().__init__(num_envs, seed)
        self.signal_at_step, self.steps = signal_at_step, 0

    def step(self, actions):
        self.steps += 1
        if self.steps == self.signal_at_step:
            os.kill(os.getpid(), signal.SIGTERM)
        return super().step(actions)


SIGNAL_AT_STEP = 2 * 16 + 5  # inside the third rollout of 16 steps


def _signalled_rank_main(rank: int, world: int, port: int, out_dir: str) -> None:
    ctx = _join_gloo(rank, world, port)
    config = _config(algo="dagger", total_steps=2 * 4 * 16 * 6, checkpoint_every=100)  # no periodic checkpoint
    env = _SignalledCorridor(config.num_envs, seed=10 + rank, signal_at_step=SIGNAL_AT_STEP if rank == 0 else None)
    trainer = Trainer(config, MLPAgent(obs_dim=env.max_d + 1, seed=0), env, Path(out_dir), ctx, progress=False)
    trainer.train()
    torch.save({"params": _params(trainer), "steps": env.steps}, Path(out_dir) / f"stopped{rank}.pt")
    D.shutdown(ctx)


def test_a_signal_to_one_rank_stops_both_inside_the_rollout_and_saves_its_start(tmp_path):
    """torchrun kills its workers 30 s after forwarding a signal, so a stop cannot wait for the update."""
    _spawn_two_ranks(_signalled_rank_main, tmp_path)
    ranks = [torch.load(tmp_path / f"stopped{r}.pt") for r in range(2)]
    assert [r["steps"] for r in ranks] == [SIGNAL_AT_STEP] * 2  # both left at the signalled step
    payload = ckpt.read_checkpoint(tmp_path / "checkpoint.pt")
    assert payload["counters"] == {"update": 2, "env_steps": 2 * 2 * 4 * 16, "world_size": 2}
    saved = MLPAgent(obs_dim=5, seed=1).network
    saved.load_state_dict(payload["network"])
    torch.testing.assert_close(torch.cat([p.flatten() for p in saved.parameters()]), ranks[0]["params"],
                               rtol=0, atol=0)
    torch.testing.assert_close(ranks[0]["params"], ranks[1]["params"], rtol=0, atol=0)


def test_teacher_driven_steps_follow_the_beta_schedule(tmp_path):
    """With beta 1 decaying to 0 over 2 updates, the first rollout executes only teacher labels and
    the third none of them forcibly (the untrained student then disagrees with the teacher)."""
    config = _config(algo="dagger", total_steps=4 * 16 * 3, teacher_drive_prob=1.0, teacher_drive_steps=4 * 16 * 2,
                     lr=1e-9)
    trainer = _trainer(tmp_path, config)
    agreement = []
    for _ in range(3):
        trainer._finished = []
        trainer._collect()
        s = trainer.storage
        agreement.append(float((s.actions == s.teacher_actions).float().mean()))
        trainer._after_update(trainer._learn(), 1.0)
    assert agreement[0] == 1.0
    assert agreement[1] < 1.0 and agreement[2] < 0.8, agreement
    assert trainer.teacher_drive_prob() == 0.0
    assert read_metrics(tmp_path)["teacher_drive_prob"][:2] == [0.5, 0.0]


def test_the_weight_average_follows_its_formula_and_resumes_exactly(tmp_path):
    config = _config(algo="dagger", total_steps=4 * 16 * 4, weight_ema=0.5)
    straight = _trainer(tmp_path / "a", config)
    snapshots = [{k: v.clone() for k, v in straight.agent.network.state_dict().items()}]
    straight.on_update = lambda info: snapshots.append(
        {k: v.clone() for k, v in straight.agent.network.state_dict().items()})
    straight.train()
    assert len(snapshots) == 5
    for key, value in straight.weight_ema.average.items():  # 1/16 w0 + 1/16 w1 + 1/8 w2 + 1/4 w3 + 1/2 w4
        w = [s[key] for s in snapshots]
        expected = (w[0] + w[1]) / 16 + w[2] / 8 + w[3] / 4 + w[4] / 2
        torch.testing.assert_close(value, expected)
    assert not torch.equal(straight.weight_ema.average["body.0.weight"], snapshots[-1]["body.0.weight"])

    def die_after_two(info):
        if info["update"] == 3:
            raise _Killed

    with pytest.raises(_Killed):
        _trainer(tmp_path / "b", config, on_update=die_after_two).train()
    resumed = _trainer(tmp_path / "b", config, resume=True)
    resumed.train()
    for key, value in straight.weight_ema.average.items():
        torch.testing.assert_close(resumed.weight_ema.average[key], value, rtol=0, atol=0)
    _trainer(tmp_path / "c", _config(algo="dagger", total_steps=4 * 16)).train()
    with pytest.raises(UserError, match="no weight average to continue"):
        _trainer(tmp_path / "c", _config(algo="dagger", total_steps=4 * 16 * 2, weight_ema=0.5), resume=True)
