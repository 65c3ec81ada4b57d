"""The trainer on the real stack: ObjectNavEnv (studio scene, expert labels) + the cpu-small OVSegDT.

DAgger must lower the imitation loss -log pi(a_teacher) on the states the student visited (labelled
by the expert), and the run must leave a loadable policy checkpoint and its weight average. That the
train SR of a scene rises takes more steps than a test may spend here: see the toy-corridor test and
the training run.
"""

import numpy as np
import pytest
import torch

from ovnav.learning import distributed as D
from ovnav.learning.config import TrainConfig
from ovnav.learning.envs import InProcessEnvs, env_config_for
from ovnav.learning.losses import dagger_loss
from ovnav.learning.ovsegdt_agent import OVSegDTAgent, resize_mask
from ovnav.learning.trainer import Trainer

SOLO = D.DistContext(rank=0, world_size=1, local_rank=0, device=torch.device("cpu"))


@pytest.fixture(scope="module")
def episodes_file(tmp_path_factory):
    from ovnav.nav.episodes import save
    from ovnav.nav.generate import GenerateConfig, generate

    path = tmp_path_factory.mktemp("eps") / "train.json.gz"
    save(path, generate(["studio"], GenerateConfig(split="train", n=6, seed=0)), "train")
    return path


def test_resize_mask_keeps_small_objects():
    mask = np.zeros((1, 640, 360), np.uint8)
    mask[0, 300, 100] = 1
    small = resize_mask(mask, 224)
    assert small.dtype == torch.uint8 and small.shape == (1, 224, 224) and int(small.sum()) >= 1


def test_dagger_on_objectnav_lowers_imitation_loss(tmp_path, episodes_file):
    torch.manual_seed(0)
    agent = OVSegDTAgent("cpu-small")
    env_config = env_config_for(episodes_file, "ovon", (64, 112), "expert", agent.policy_config.text_encoder)
    envs = InProcessEnvs(env_config, num_envs=1, seed=0)
    config = TrainConfig(algo="dagger", num_envs=1, rollout_steps=8, total_steps=8, ppo_epochs=6,
                         num_minibatches=1, lr=1e-3, lr_schedule="constant", entropy_coef=0.0, checkpoint_every=2,
                         weight_ema=0.75)
    trainer = Trainer(config, agent, envs, tmp_path, SOLO, progress=False,
                      policy_metadata={"data": str(episodes_file)})
    initial = {k: v.clone() for k, v in agent.network.state_dict().items()}
    try:
        # the first rollout's states and labels, kept to measure the imitation loss before and after
        trainer._finished = []
        trainer._collect()
        s = trainer.storage
        batch = s.minibatches(1, torch.zeros(8, 1), torch.zeros(8, 1), 100, 500, False, torch.Generator())[0]
        labels = batch.teacher_actions[batch.valid]
        assert (labels >= 0).all()

        def imitation_loss() -> float:
            with torch.no_grad():
                logits, _, _ = agent.forward_chunks(batch.inputs, batch.position_ids, batch.valid)
            return float(dagger_loss(logits[batch.valid], labels).mean())

        before = imitation_loss()
        trainer._after_update(trainer._learn(), 1.0)  # 6 epochs on these states and labels
        after = imitation_loss()
        trainer.train()  # nothing left to collect: the final checkpoint and the policy export
    finally:
        envs.close()
    assert after < 0.85 * before, (before, after)
    from ovnav.policy.checkpoint import load_checkpoint

    saved = load_checkpoint(tmp_path / "policy")
    assert saved.metadata["steps"] == 8 and saved.metadata["algorithm"] == "dagger"
    for name, value in saved.model.state_dict().items():
        torch.testing.assert_close(value, agent.network.state_dict()[name])
    average = load_checkpoint(tmp_path / "policy_ema")  # one update: 0.75 x the start + 0.25 x after it
    assert average.metadata["weight_ema"] == 0.75 and average.metadata["steps"] == 8
    moved = 0
    for name, value in average.model.state_dict().items():
        torch.testing.assert_close(value, 0.75 * initial[name] + 0.25 * agent.network.state_dict()[name])
        moved += int(not torch.equal(initial[name], agent.network.state_dict()[name]))
    assert moved > 10


def test_fine_tuning_on_predicted_masks_keeps_gt_targets_and_a_frozen_mask_encoder(tmp_path, episodes_file):
    """``platform train --segmenter embedded``: the policy sees predicted masks, L_seg's target is the GT
    mask, and the goal-mask encoder (weights and running statistics) does not change."""
    from ovnav.learning.train_cli import env_wrapper

    torch.manual_seed(0)
    agent = OVSegDTAgent("cpu-small")
    agent.freeze_mask_encoder()
    encoder_before = {k: v.clone() for k, v in agent.network.goal_mask_encoder.state_dict().items()}
    fusion_before = agent.network.fusion.weight.clone()
    env_config = env_config_for(episodes_file, "ovon", (64, 112), "expert", agent.policy_config.text_encoder)
    envs = InProcessEnvs(env_config, num_envs=1, seed=0, wrap=env_wrapper({"segmenter": "embedded"}))
    config = TrainConfig(algo="ppo", num_envs=1, rollout_steps=6, total_steps=6, num_minibatches=1,
                         lr=1e-3, checkpoint_every=10)
    trainer = Trainer(config, agent, envs, tmp_path, SOLO, progress=False)
    try:
        trainer._finished = []
        trainer._collect()
        stored = trainer.storage.inputs
        assert "seg_target" in stored and stored["seg_target"].shape == stored["mask"].shape
        gt = resize_mask(envs.envs[0].unwrapped._scene.renderer.render(envs.envs[0].unwrapped.world.data)
                         .category_id == envs.envs[0].unwrapped._category_id, agent.policy_config.mask_px)
        assert torch.equal(trainer.pending_inputs["seg_target"][0], gt[0])  # the target is the simulator's mask
        trainer._after_update(trainer._learn(), 1.0)
    finally:
        envs.close()
    for name, value in agent.network.goal_mask_encoder.state_dict().items():
        assert torch.equal(value, encoder_before[name]), name
    assert not torch.equal(agent.network.fusion.weight, fusion_before)
    assert all(p.requires_grad is False for p in agent.network.goal_mask_encoder.parameters())


class _Killed(Exception):
    pass


def test_resume_continues_the_objectnav_episodes_exactly(tmp_path, episodes_file):
    """Killed after update 2 (checkpoint of update 1 kept), resumed: the envs continue the episodes in
    flight, so the parameters equal an uninterrupted run's bit for bit."""
    config = TrainConfig(algo="ealm", num_envs=2, rollout_steps=6, total_steps=2 * 6 * 3, ppo_epochs=1,
                         num_minibatches=1, lr=1e-3, checkpoint_every=1, teacher_drive_prob=0.5)

    def trainer(run_dir, resume=False, on_update=None) -> tuple[Trainer, InProcessEnvs]:
        torch.manual_seed(0)
        agent = OVSegDTAgent("cpu-small")
        env_config = env_config_for(episodes_file, "ovon", (64, 112), "expert", agent.policy_config.text_encoder)
        envs = InProcessEnvs(env_config, num_envs=2, seed=0)
        return Trainer(config, agent, envs, run_dir, SOLO, resume=resume, progress=False, on_update=on_update), envs

    def params(t: Trainer) -> torch.Tensor:
        return torch.cat([p.detach().flatten() for p in t.agent.network.parameters()])

    def die_at_two(info):
        if info["update"] == 2:
            raise _Killed

    runs = {}
    for name, kill in (("straight", None), ("killed", die_at_two)):
        t, envs = trainer(tmp_path / name, on_update=kill)
        try:
            if kill is None:
                t.train()
                runs[name] = params(t)
            else:
                with pytest.raises(_Killed):
                    t.train()
        finally:
            envs.close()
    resumed, envs = trainer(tmp_path / "killed", resume=True)
    try:
        assert resumed.update == 1 and resumed.notes == []
        resumed.train()
    finally:
        envs.close()
    torch.testing.assert_close(params(resumed), runs["straight"], rtol=0, atol=0)
