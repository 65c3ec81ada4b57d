"""The goal-heading auxiliary loss: its exact value, its weight in the update's total, and on the real stack
(studio episodes, expert labels, cpu-small with the head) the rollout and the replay keeping each state's code,
and an update lowering the loss on those states."""

import math
from dataclasses import replace

import pytest
import torch

from ovnav.learning import distributed as D
from ovnav.learning.config import TrainConfig
from ovnav.learning.envs import InProcessEnvs, env_config_for
from ovnav.learning.ovsegdt_agent import OVSegDTAgent, goal_heading_loss
from ovnav.learning.trainer import Trainer
from ovnav.learning.update import auxiliary_loss
from ovnav.nav.goal_heading import CODES, goal_heading_code
from ovnav.policy.config import preset

SOLO = D.DistContext(rank=0, world_size=1, local_rank=0, device=torch.device("cpu"))


def test_goal_heading_loss_is_the_cross_entropy_of_the_steps_with_a_code():
    logits = torch.zeros(3, CODES)
    logits[2, 5] = 2.0
    codes = torch.tensor([0, -1, 5])
    # step 0: uniform, -log(1/13); step 1 has no code; step 2: -log(e^2 / (e^2 + 12))
    expected = (math.log(13) + math.log((math.exp(2) + 12) / math.exp(2))) / 2
    assert float(goal_heading_loss(logits, codes)) == pytest.approx(expected, rel=1e-6)
    none = goal_heading_loss(logits.requires_grad_(), torch.full((3,), -1))
    assert float(none.detach()) == 0.0 and none.requires_grad  # still a function of the head (DDP needs every gradient)


def test_auxiliary_loss_weights_each_term_by_its_coefficient():
    config = TrainConfig(seg_loss_coef=1.0, goal_heading_loss_coef=0.5)
    total = auxiliary_loss(config, {"seg": torch.tensor(0.4), "goal_heading": torch.tensor(2.0)})
    assert float(total) == pytest.approx(1.4)
    assert float(auxiliary_loss(config, {})) == 0.0
    with pytest.raises(ValueError, match="no TrainConfig coefficient"):
        auxiliary_loss(config, {"depth": torch.tensor(1.0)})


def test_rollout_and_replay_keep_the_codes_and_an_update_lowers_the_loss(tmp_path):
    from ovnav.nav.episodes import save
    from ovnav.nav.generate import GenerateConfig, generate

    episodes = save(tmp_path / "train.json.gz", generate(["studio"], GenerateConfig(split="train", n=4, seed=0)),
                    "train")
    torch.manual_seed(0)
    agent = OVSegDTAgent(replace(preset("cpu-small"), goal_heading_head=True))
    env_config = env_config_for(episodes, "ovon", (64, 112), "expert", agent.policy_config.text_encoder,
                                goal_heading=True)
    envs = InProcessEnvs(env_config, num_envs=1, seed=0)
    config = TrainConfig(algo="dagger", num_envs=1, rollout_steps=8, total_steps=8, ppo_epochs=6, num_minibatches=1,
                         lr=1e-3, lr_schedule="constant", entropy_coef=0.0, goal_heading_loss_coef=1.0,
                         dagger_replay_steps=64, dagger_replay_minibatches=1, checkpoint_every=10)
    trainer = Trainer(config, agent, envs, tmp_path, SOLO, progress=False)
    try:
        first_code = goal_heading_code(envs.envs[0].privileged_state())
        trainer._finished = []
        trainer._collect()
        storage = trainer.storage
        codes = storage.inputs["goal_heading"][:, 0]
        assert int(codes[0]) == first_code and bool(((codes >= 0) & (codes < CODES)).all())
        batch = storage.minibatches(1, torch.zeros(8, 1), torch.zeros(8, 1), 100, 500, False, torch.Generator())[0]

        def loss() -> float:
            with torch.no_grad():
                return float(agent.forward_chunks(batch.inputs, batch.position_ids, batch.valid)[2]["goal_heading"])

        before = loss()
        stats = trainer._learn()
        after = loss()
    finally:
        envs.close()
    assert after < 0.85 * before, (before, after)
    assert "loss/goal_heading" in stats and "replay/goal_heading_loss" in stats
    replayed = torch.cat([c.inputs["goal_heading"] for c in trainer.replay.chunks])  # episode pieces, in order
    assert torch.equal(replayed, codes), (replayed, codes)
