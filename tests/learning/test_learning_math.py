"""Exact values of GAE, the PPO and value losses, EALM lambda, the schedules and chunking."""

import math

import pytest
import torch

from ovnav.learning import losses
from ovnav.learning.config import TrainConfig
from ovnav.learning.gae import compute_gae, discounted_returns
from ovnav.learning.mixing import LossMixer, ealm_lambda, linear_handover
from ovnav.learning.rollout import RolloutStorage
from ovnav.learning.update import learning_rate


def test_gae_exact_values_with_episode_end_and_bootstrap():
    rewards = torch.tensor([[1.0], [0.0], [2.0]])
    values = torch.tensor([[0.5], [0.2], [0.1]])
    dones = torch.tensor([[False], [True], [False]])
    adv, ret = compute_gae(rewards, values, dones, torch.tensor([0.3]), gamma=0.9, gae_lambda=0.8)
    assert adv[:, 0].tolist() == pytest.approx([0.536, -0.2, 2.17])
    assert ret[:, 0].tolist() == pytest.approx([1.036, 0.0, 2.27])


def test_gae_lambda_one_equals_discounted_returns_minus_values():
    g = torch.Generator().manual_seed(0)
    rewards, values = torch.randn(7, 3, generator=g), torch.randn(7, 3, generator=g)
    dones = torch.rand(7, 3, generator=g) < 0.3
    last = torch.randn(3, generator=g)
    adv, _ = compute_gae(rewards, values, dones, last, gamma=0.97, gae_lambda=1.0)
    torch.testing.assert_close(adv, discounted_returns(rewards, dones, last, 0.97) - values)


def test_clipped_ppo_surrogate_exact():
    old = torch.log(torch.tensor([0.2, 0.4, 0.5]))
    new = old + torch.log(torch.tensor([1.5, 0.5, 1.1]))
    loss, ratio = losses.ppo_surrogate(new, old, torch.tensor([2.0, -1.0, 1.0]), clip_param=0.2)
    assert ratio.tolist() == pytest.approx([1.5, 0.5, 1.1])
    assert loss.tolist() == pytest.approx([-2.4, 0.8, -1.1])


def test_value_clipping_exact():
    v = losses.value_loss(torch.tensor([1.0, 1.0]), torch.tensor([0.5, 0.9]), torch.tensor([2.0, 0.0]), 0.2)
    assert v.tolist() == pytest.approx([0.845, 0.5])
    unclipped = losses.value_loss(torch.tensor([1.0]), torch.tensor([0.5]), torch.tensor([2.0]), 0.0)
    assert unclipped.tolist() == pytest.approx([0.5])


def test_dagger_loss_and_entropy_exact():
    logits = torch.log(torch.tensor([[0.7, 0.1, 0.1, 0.1]]))
    assert losses.dagger_loss(logits, torch.tensor([0])).item() == pytest.approx(-math.log(0.7))
    assert losses.entropy(logits).item() == pytest.approx(-(0.7 * math.log(0.7) + 0.3 * math.log(0.1)))


def test_ealm_lambda_at_given_entropies():
    h = torch.tensor([0.2, 0.35, 0.45, 0.55, 0.75, 1.0])
    assert ealm_lambda(h).tolist() == pytest.approx([1.0, 1.0, 0.75, 0.5, 0.0, 0.0])
    assert ealm_lambda(0.5, h_low=0.3, h_high=0.7) == pytest.approx(0.5)


def test_ealm_ema_lambda_is_zero_before_first_value_then_follows_ema():
    mixer = LossMixer(TrainConfig(algo="ealm"))
    dummy = torch.zeros(4)
    first = mixer.mix(dummy, 0.5, env_steps=0, update=0)
    assert first.lam == 0.0 and first.dagger == 1.0 and mixer.entropy_ema == pytest.approx(0.5)
    second = mixer.mix(dummy, 0.3, env_steps=0, update=0)
    assert second.lam == pytest.approx(0.625) and mixer.entropy_ema == pytest.approx(0.49)
    assert mixer.mix(dummy, 0.3, 0, 0).lam == pytest.approx(0.65)
    restored = LossMixer(TrainConfig(algo="ealm"))
    restored.load_state_dict(mixer.state_dict())
    assert restored.entropy_ema == mixer.entropy_ema


def test_ealm_per_sample_mode():
    mixer = LossMixer(TrainConfig(algo="ealm", ealm_lambda_mode="per-sample"))
    mix = mixer.mix(torch.tensor([0.35, 0.55, 0.75]), 0.55, 0, 0)
    assert mix.ppo.tolist() == pytest.approx([1.0, 0.5, 0.0])
    assert mix.dagger.tolist() == pytest.approx([0.0, 0.5, 1.0])
    assert mix.lam == pytest.approx(0.5)


def test_early_switcher_schedule():
    assert [linear_handover(s, 40_000_000, 60_000_000) for s in (0, 40_000_000, 50_000_000, 60_000_000, 9e7)] == [
        0.0, 0.0, 0.5, 1.0, 1.0]
    mixer = LossMixer(TrainConfig(algo="early-switch", switch_start_steps=100, switch_end_steps=300))
    mix = mixer.mix(torch.zeros(1), 1.0, env_steps=250, update=3)
    assert (mix.ppo, mix.dagger, mix.lam) == pytest.approx((0.75, 0.25, 0.75))


def test_dagrl_dagger_then_critic_warmup_then_ppo():
    mixer = LossMixer(TrainConfig(algo="dagrl", dagrl_switch_steps=1000, dagrl_critic_warmup_updates=2))
    h = torch.zeros(1)
    assert mixer.mix(h, 1.0, 500, 0).dagger == 1.0
    assert mixer.mix(h, 1.0, 1000, 5).critic_only
    assert mixer.mix(h, 1.0, 1100, 6).critic_only
    late = mixer.mix(h, 1.0, 1200, 7)
    assert not late.critic_only and late.ppo == 1.0 and late.dagger == 0.0


def test_fixed_sum_and_pure_algorithms():
    h = torch.zeros(1)
    assert LossMixer(TrainConfig(algo="dagger-ppo")).mix(h, 1.0, 0, 0).ppo == 1.0
    assert LossMixer(TrainConfig(algo="dagger-ppo")).mix(h, 1.0, 0, 0).dagger == 1.0
    assert LossMixer(TrainConfig(algo="ppo")).mix(h, 0.0, 0, 0).lam == 1.0
    assert LossMixer(TrainConfig(algo="dagger")).mix(h, 0.0, 0, 0).lam == 0.0
    assert LossMixer(TrainConfig(algo="ppo", critic_warmup_updates=1)).mix(h, 0.0, 0, 0).critic_only


def test_linear_and_constant_learning_rate():
    assert learning_rate(TrainConfig(), 0, 10) == pytest.approx(2.5e-4)
    assert learning_rate(TrainConfig(), 5, 10) == pytest.approx(1.25e-4)
    assert learning_rate(TrainConfig(lr_schedule="constant"), 5, 10) == pytest.approx(2.5e-4)


def _filled_storage(episode_steps: list[list[int]]) -> RolloutStorage:
    steps, envs = len(episode_steps[0]), len(episode_steps)
    storage = RolloutStorage(steps, envs)
    for t in range(steps):
        storage.insert(
            {"x": torch.arange(envs, dtype=torch.float32).unsqueeze(1) * 100 + t},
            torch.tensor([episode_steps[n][t] for n in range(envs)]),
            torch.zeros(envs), torch.zeros(envs), torch.zeros(envs), torch.zeros(envs),
            torch.zeros(envs, dtype=torch.bool), torch.zeros(envs),
        )
    return storage


def test_chunks_split_at_episode_starts_and_context():
    storage = _filled_storage([[7, 8, 0, 1, 2, 3], [0, 1, 2, 3, 4, 5]])
    assert [(c.env, c.start, c.length) for c in storage.chunks(context_length=100)] == [
        (0, 0, 2), (0, 2, 4), (1, 0, 6)]
    assert [(c.env, c.start, c.length) for c in storage.chunks(context_length=4)] == [
        (0, 0, 2), (0, 2, 4), (1, 0, 4), (1, 4, 2)]


def test_minibatches_cover_every_step_once_with_position_ids_in_range():
    storage = _filled_storage([[7, 8, 0, 1, 2, 3], [0, 1, 2, 3, 4, 5], [3, 4, 5, 0, 1, 2]])
    zeros = torch.zeros(6, 3)
    g = torch.Generator().manual_seed(1)
    batches = storage.minibatches(2, zeros, zeros, 100, 10, True, g)
    seen = torch.cat([mb.inputs["x"][mb.valid] for mb in batches]).flatten().sort().values
    assert seen.tolist() == sorted(float(n * 100 + t) for n in range(3) for t in range(6))
    assert abs(batches[0].num_steps - batches[1].num_steps) <= 3
    for mb in batches:
        pos = mb.position_ids
        assert int(pos[mb.valid].max()) < 10
        lengths = mb.valid.sum(1)
        for row, length in zip(pos, lengths):
            assert row[:length].tolist() == list(range(int(row[0]), int(row[0]) + int(length)))
    true_ids = storage.minibatches(2, zeros, zeros, 100, 500, False, g)
    firsts = sorted(int(mb.position_ids[b, 0]) for mb in true_ids for b in range(mb.valid.shape[0]))
    assert firsts == [0, 0, 0, 3, 7]
