"""Env steps per second for 1 and N workers, next to the raw physics+render limit of the same scene.

    platform bench env [--scene apartment_4] [--steps 200] [--workers 2] [--json]

``raw``: ``World.execute`` of a random move then one ``CameraRenderer.render`` (RGB + segmentation, as
the env renders) on the env's own world and renderer, nothing else: the limit the env cannot beat.
``env_1``: ``ObjectNavEnv.step`` with the same random moves (goal mask, distance lookup, reward, info;
resets included). ``env_N``: the vectorised env with N spawned workers, counted as env steps summed
over workers. Raw and env_1 run interleaved for ``--rounds`` rounds (best of each), so both see the
same machine load; absolute numbers depend on the machine and its load.
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from ovnav.console import emit


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", default="apartment_4", help="shipped scene name or MJCF path")
    parser.add_argument("--episodes", default=None, help="episode file (default: 20 generated in the scene)")
    parser.add_argument("--steps", type=int, default=200, help="steps per measurement (per worker for env_N)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=3, help="interleaved raw/env rounds; the best counts")
    parser.add_argument("--camera", default="ovon")
    parser.add_argument("--json", action="store_true")


def _random_moves(n: int, seed: int = 0) -> list[int]:
    return [int(a) for a in np.random.default_rng(seed).integers(1, 4, size=n)]  # forward/left/right


def bench_single(config, embeddings, steps: int, rounds: int) -> tuple[float, float]:
    """Best-of-``rounds`` (raw, env) steps/s, interleaved, on the same world and renderer."""
    from ovnav.nav.env import ObjectNavEnv
    from ovnav.sim.actions import Action

    env = ObjectNavEnv(config, goal_embeddings=embeddings)
    best_raw = best_env = 0.0
    try:
        for r in range(rounds):
            env.reset(seed=r)
            start = time.perf_counter()
            for a in _random_moves(steps, seed=r):
                env.world.execute(Action(a))
                env.renderer.render(env.world.data)
            best_raw = max(best_raw, steps / (time.perf_counter() - start))
            env.reset(seed=r)
            start = time.perf_counter()
            for a in _random_moves(steps, seed=r):
                _, _, terminated, truncated, _ = env.step(a)
                if terminated or truncated:
                    env.reset()
            best_env = max(best_env, steps / (time.perf_counter() - start))
    finally:
        env.close()
    return best_raw, best_env


def bench_vector(config, embeddings, steps: int, workers: int) -> float:
    from ovnav.nav.vector_env import VectorObjectNavEnv

    with VectorObjectNavEnv(config, workers, seed=0, goal_embeddings=embeddings) as envs:
        envs.reset()
        moves = np.array(_random_moves(steps * workers)).reshape(steps, workers)
        start = time.perf_counter()
        for actions in moves:
            envs.step(actions)
        return steps * workers / (time.perf_counter() - start)


def run(args: argparse.Namespace) -> int:
    from ovnav.nav import episodes as episode_io
    from ovnav.nav.env import EnvConfig, embed_goal_texts
    from ovnav.nav.generate import GenerateConfig, generate

    with tempfile.TemporaryDirectory() as tmp:
        path = args.episodes
        if path is None:
            episodes = generate([args.scene], GenerateConfig(split="train", n=20, seed=0))
            path = str(episode_io.save(Path(tmp) / "bench.json", episodes, "train"))
        config = EnvConfig(episodes=path, camera=args.camera, max_steps=10**9)
        embeddings = embed_goal_texts([e.goal_text for e in episode_io.load(path)], config.text_encoder)
        raw, env_1 = bench_single(config, embeddings, args.steps, args.rounds)
        env_n = bench_vector(config, embeddings, args.steps, args.workers)
    result = {
        "scene": args.scene,
        "camera": args.camera,
        "steps": args.steps,
        "rounds": args.rounds,
        "workers": args.workers,
        "raw_steps_per_s": raw,
        "env_1_steps_per_s": env_1,
        f"env_{args.workers}_steps_per_s": env_n,
        "env_1_over_raw": env_1 / raw,
        f"env_{args.workers}_over_env_1": env_n / env_1,
    }
    text = (f"{args.scene} ({args.camera}): raw physics+render {raw:.1f} steps/s | env x1 {env_1:.1f} "
            f"({env_1 / raw:.0%} of raw) | env x{args.workers} {env_n:.1f} ({env_n / env_1:.2f}x env x1)")
    emit(result, args.json, text)
    return 0
