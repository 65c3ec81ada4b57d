"""A toy-corridor training run as its own process, for the signal tests: ``python THIS RUN_DIR``.

The corridor env sleeps 50 ms per batched step so a signal lands in the middle of a rollout.
"""

import sys
import time
from pathlib import Path

import torch

from learning_toys import CorridorVecEnv, MLPAgent
from ovnav.learning import distributed as D
from ovnav.learning.config import TrainConfig
from ovnav.learning.trainer import Trainer

CONFIG = TrainConfig(algo="ealm", num_envs=4, rollout_steps=16, total_steps=4 * 16 * 12, lr=3e-3, checkpoint_every=2,
                     seed=5)
SOLO = D.DistContext(rank=0, world_size=1, local_rank=0, device=torch.device("cpu"))


class SlowCorridor(CorridorVecEnv):
    def step(self, actions):
        time.sleep(0.05)
        return super().step(actions)


def make_trainer(run_dir: Path, resume: bool = False, slow: bool = False) -> Trainer:
    env = (SlowCorridor if slow else CorridorVecEnv)(CONFIG.num_envs, seed=1)
    return Trainer(CONFIG, MLPAgent(obs_dim=env.max_d + 1, seed=0), env, run_dir, SOLO, resume=resume,
                   progress=False)


if __name__ == "__main__":
    torch.set_num_threads(1)
    make_trainer(Path(sys.argv[1]), slow=True).train()
