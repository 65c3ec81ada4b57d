"""End-to-end training speed: env steps per second with the CPU preset, and where the time goes.

    platform bench train --json

Measured in one run on one scene: (1) the envs alone (random actions, teacher labels on): the raw
limit; (2) training updates (collect + GAE + update) with the policy preset. Reports steps/s of
both, their ratio, and the shares of the training wall time spent stepping envs, in policy
inference (frozen encoder + acting step) and in the update.
"""

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ovnav.learning.config import HelpFormatter

    parser.formatter_class = HelpFormatter
    parser.add_argument("--config", default="cpu-small", help="policy preset")
    parser.add_argument("--scene", default="studio", help="scene to generate the episodes in")
    parser.add_argument("--envs", type=int, default=4, help="envs (in this process; the shipped recipe: 4 per rank)")
    parser.add_argument("--rollout-steps", type=int, default=50, help="steps per env per update")
    parser.add_argument("--updates", type=int, default=2, help="training updates to time (after one warm-up)")
    parser.add_argument("--image-size", default="90x160", metavar="WxH", help="render size (the shipped recipe)")
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads")
    parser.add_argument("--json", action="store_true", help="print JSON")


def run(args: argparse.Namespace) -> int:
    import torch

    from ovnav.console import emit
    from ovnav.learning import distributed as D
    from ovnav.learning.config import TrainConfig
    from ovnav.learning.envs import InProcessEnvs, env_config_for
    from ovnav.learning.ovsegdt_agent import OVSegDTAgent
    from ovnav.sim.camera import parse_image_size
    from ovnav.learning.trainer import Trainer
    from ovnav.nav.episodes import save
    from ovnav.nav.generate import GenerateConfig, generate

    if args.threads:
        torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory(prefix="bench-train-") as tmp:
        tmp = Path(tmp)
        episodes = save(tmp / "train.json.gz", generate([args.scene], GenerateConfig(split="train", n=20)), "train")
        agent = OVSegDTAgent(args.config)
        env_config = env_config_for(episodes, "ovon", parse_image_size(args.image_size), "expert",
                                    agent.policy_config.text_encoder)
        envs = InProcessEnvs(env_config, args.envs, seed=0)
        try:
            envs.reset()
            rng = np.random.default_rng(0)
            n_raw = args.envs * args.rollout_steps
            t0 = time.perf_counter()
            for _ in range(args.rollout_steps):
                envs.step(rng.integers(1, agent.num_actions, size=args.envs))
            raw_s = time.perf_counter() - t0
            steps_per_update = args.envs * args.rollout_steps
            config = TrainConfig(algo="ealm", num_envs=args.envs, rollout_steps=args.rollout_steps,
                                 total_steps=steps_per_update * (args.updates + 1), checkpoint_every=10**6)
            ctx = D.DistContext(rank=0, world_size=1, local_rank=0, device=torch.device("cpu"))
            marks: dict = {}

            def mark(info: dict) -> None:  # time from the end of the warm-up update to the end of the last
                if info["update"] == 1:
                    trainer.timings = dict.fromkeys(trainer.timings, 0.0)
                    marks["start"] = time.perf_counter()
                marks["end"] = time.perf_counter()
                marks["timings"] = dict(trainer.timings)

            trainer = Trainer(config, agent, envs, tmp / "run", ctx, progress=False, on_update=mark)
            trainer.train()
            wall_s = marks["end"] - marks["start"]
        finally:
            envs.close()
    timed_steps = args.updates * steps_per_update
    train_sps = timed_steps / wall_s
    raw_sps = n_raw / raw_s
    shares = {k.replace("_s", "_share"): v / wall_s for k, v in marks["timings"].items()}
    report = {
        "config": args.config, "envs": args.envs, "rollout_steps": args.rollout_steps, "updates": args.updates,
        "image_size": args.image_size, "torch_threads": torch.get_num_threads(),
        "train_steps_per_s": train_sps, "env_only_steps_per_s": raw_sps,
        "ratio": train_sps / raw_sps if raw_sps > 0 else math.nan,
        **shares, "other_share": max(0.0, 1.0 - sum(shares.values())),
    }
    text = (f"training {train_sps:.2f} steps/s vs envs alone {raw_sps:.1f} steps/s (ratio {report['ratio']:.3f}); "
            f"time shares: env {shares['env_share']:.2f}, inference {shares['inference_share']:.2f}, "
            f"update {shares['update_share']:.2f}")
    emit(report, args.json, text)
    return 0
