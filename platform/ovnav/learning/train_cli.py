"""Train an OVSegDT policy with EALM, PPO, DAgger or a baseline schedule (checkpointed, resumable).

    platform train --algo ealm --config cpu-small --envs 4 --steps 200000 --episodes train.json.gz --out runs/ealm
    platform train --out runs/ealm --resume                  # continue exactly where the last checkpoint left off
    torchrun --nproc-per-node 2 -m ovnav train ...           # DDP: each rank its own envs, rank 0 writes
    platform train --algo ppo --init policies/ovsegdt --segmenter embedded --lr 1.5e-5 --out runs/ft
                                                             # fine-tune on predicted masks (GT still drives
                                                             # r_sem and L_seg; the mask encoder is frozen)

The run directory holds ``config.json`` (the resolved config, the command that started the run and each
``--resume`` command since), ``metrics.csv`` and TensorBoard
events (``tb/``), ``checkpoint.pt`` (every --checkpoint-every updates and at exit, atomic) and, at
the end, ``policy/`` (safetensors weights + config, loadable by ``platform eval --policy``).
SIGINT/SIGTERM save and exit; a SIGKILL loses at most --checkpoint-every updates. A signal sent to
torchrun reaches the ranks, but torchrun SIGKILLs them 30 s later, and saving a large DAgger replay
(286 MB per rank at 18,000 replayed steps) can take longer on a slow machine: the cut save
leaves the previous checkpoint in place, and the updates after it are lost.
"""

import argparse
import sys
from pathlib import Path

from ovnav.console import emit
from ovnav.errors import UserError
from ovnav.learning.config import (ALGOS, CONFIG_JSON, HelpFormatter, TrainConfig, add_config_arguments,
                                   config_overrides, load_config, save_config)
from ovnav.nav.teachers import TEACHERS
from ovnav.perception.predicted_masks import add_segmenter_arguments
from ovnav.sim.camera import PROFILES, parse_image_size

INPUT_OPTIONS = (
    ("--bump-input", "the bump (was the last action a blocked forward move?)"),
    ("--visit-input", "the step's visit code from odometry (back where it was? facing where it came from? not in the "
                      "paper; ovnav.nav.visits)"),
    ("--turn-input", "the step's turn code (how many turns since it last moved forward? not in the paper; "
                     "ovnav.nav.turns)"),
    ("--goal-depth-input", "the goal's distance from the depth image (not in the paper; ovnav.policy.goal_depth)"),
    ("--free-space-input", "how far the view is open in each of a few directions, from the depth image (not in the "
                           "paper; ovnav.policy.free_space)"),
    ("--pose-input", "its position and heading in the episode's start frame, from odometry (Habitat's GPS and "
                     "compass; not in the paper; ovnav.nav.episode_pose)"),
    ("--image-regions", "the image encoder's activations averaged over each quadrant of the frame (not in the paper; "
                        "EfficientNet-Lite0 only, ovnav.policy.image_encoder)"),
)
"""The options that give a network another input (``PolicyConfig``'s flags), and what each input is."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = HelpFormatter
    parser.add_argument("--out", required=True, type=Path, help="run directory (created)")
    parser.add_argument("--json", action="store_true", help="print the final summary as JSON")
    keep = argparse.SUPPRESS  # absent: the saved value on --resume, else the default named in the help
    parser.add_argument("--algo", choices=ALGOS, default=keep, help="training algorithm (default: ealm)")
    parser.add_argument("--config", default=keep, help="policy preset of ovnav.policy.config (default: cpu-small)")
    parser.add_argument("--envs", type=int, default=keep, help="environments per rank (default: 40)")
    parser.add_argument("--steps", type=int, default=keep, help="total env steps over all ranks (default: 200M)")
    parser.add_argument("--resume", action="store_true", help="continue the run in --out from its checkpoint")
    parser.add_argument("--episodes", type=Path, default=None, help="training episode file (platform episodes)")
    parser.add_argument("--scenes", nargs="+", default=None,
                        help="scenes to generate train episodes from into the run dir (when --episodes is absent)")
    parser.add_argument("--n-episodes", type=int, default=200, help="episodes to generate with --scenes")
    parser.add_argument("--camera", default="ovon",
                        help=f"camera profile (ovnav.sim.camera: {', '.join(PROFILES)})")
    parser.add_argument("--image-size", default=None, metavar="WxH",
                        help="render at W x H pixels instead of the profile's (same FOV), e.g. 180x320")
    parser.add_argument("--in-process", action="store_true",
                        help="step the envs in this process instead of one worker process each (contended CPUs)")
    parser.add_argument("--teacher", default="expert", choices=tuple(TEACHERS),
                        help="teacher labelling states for DAgger (ovnav.nav.teachers)")
    parser.add_argument("--init", type=Path, default=None, help="start from this policy checkpoint directory")
    for option, takes in INPUT_OPTIONS:
        parser.add_argument(option, action="store_true",
                            help=f"the network also takes {takes}; with --init, the checkpoint's network gains that "
                                 "input and starts computing the same function")
    parser.add_argument("--context", type=int, default=None, metavar="STEPS",
                        help="steps the network attends to: its window at inference and the longest training chunk "
                             "(--context-length follows the window, this one or the --init checkpoint's, unless "
                             "given); no weight depends on it, so with --init the checkpoint's network gets this "
                             "window. Chunks never cross a rollout, so give "
                             "--rollout-steps at least this long (default: the network's own, 100)")
    parser.add_argument("--dropout", type=float, default=None, metavar="P",
                        help="dropout probability on the image features and the transformer's residual branches in "
                             "training updates (not in the paper; none when acting); no weight depends on it, so with "
                             "--init the checkpoint's network gets it (default: the network's own, 0)")
    parser.add_argument("--encoder-weights", default=None, help="local weights of the image encoder (SigLIP)")
    parser.add_argument("--device", choices=("auto", "cpu", "cuda"), default="auto")
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads per rank")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_segmenter_arguments(parser)
    add_config_arguments(parser, skip=("algo", "num_envs", "total_steps"))


def resolve_run(args: argparse.Namespace) -> tuple[TrainConfig, dict]:
    """The run's training config and settings: saved ones on --resume, overridden by given options; a new run
    trains on chunks as long as its network's window (``PolicyConfig.context``) unless --context-length is given."""
    overrides = config_overrides(args)
    for name, key in (("algo", "algo"), ("envs", "num_envs"), ("steps", "total_steps")):
        if getattr(args, name, None) is not None:
            overrides[key] = getattr(args, name)
    for option in ("context", "dropout"):
        if args.resume and getattr(args, option, None) is not None:
            raise UserError(f"--{option} sets the {option} of a new run's network; {args.out} keeps the one it "
                            f"started with (drop --{option}, or start a new run with --init)")
    config_path = args.out / CONFIG_JSON
    if args.resume:
        saved, settings = load_config(config_path)
        config = TrainConfig.from_dict({**saved.to_dict(), **overrides}, source="command line")
        return config, settings
    if (args.out / "checkpoint.pt").exists():
        raise UserError(f"{args.out} already holds a run; pass --resume to continue it or choose another --out")
    config = TrainConfig.from_dict({**TrainConfig(num_envs=40).to_dict(), **overrides}, source="command line")
    settings = {
        "policy": getattr(args, "config", None) or (None if args.init else "cpu-small"),
        "episodes": str(args.episodes) if args.episodes else None,
        "scenes": args.scenes,
        "n_episodes": args.n_episodes,
        "camera": args.camera,
        "image_size_px": list(parse_image_size(args.image_size) or []) or None,
        "teacher": args.teacher,
        "init": str(args.init) if args.init else None,
        "bump_input": bool(args.bump_input),
        "visit_input": bool(args.visit_input),
        "turn_input": bool(args.turn_input),
        "goal_depth_input": bool(args.goal_depth_input),
        "free_space_input": bool(args.free_space_input),
        "pose_input": bool(args.pose_input),
        "image_regions": bool(args.image_regions),
        "goal_heading_head": config.goal_heading_loss_coef > 0.0,
        "context": args.context,
        "dropout": args.dropout,
        "segmenter": args.segmenter,
        "segmenter_weights": str(args.segmenter_weights) if args.segmenter_weights else None,
        "segmenter_thresholds": str(args.segmenter_thresholds) if args.segmenter_thresholds else None,
        "lighting_seed": args.lighting_seed,
        "segmenter_image_size_px": list(parse_image_size(args.segmenter_image_size) or []) or None,
    }
    if "context_length" not in overrides:  # train on chunks as long as the window the network acts with
        config = TrainConfig.from_dict({**config.to_dict(), "context_length": policy_config_of(settings).context},
                                       source="the network's context")
    return config, settings


def run_commands(settings: dict, resume: bool, argv: list[str]) -> dict:
    """The config's ``command`` (what started the run) and ``resumed_with`` (each ``--resume`` command since)."""
    if not resume or "command" not in settings:
        return {"command": argv, "resumed_with": []}
    return {"command": settings["command"], "resumed_with": [*settings.get("resumed_with", []), argv]}


def env_wrapper(settings: dict):
    """The picklable per-env wrapper of a run's predicted-mask and lighting settings (None: plain envs)."""
    if settings.get("segmenter") in (None, "gt") and settings.get("lighting_seed") is None:
        return None
    import functools

    from ovnav.perception.predicted_masks import wrap_env

    return functools.partial(wrap_env, segmenter=settings.get("segmenter"),
                             weights=settings.get("segmenter_weights"),
                             thresholds=settings.get("segmenter_thresholds"),
                             lighting_seed=settings.get("lighting_seed"),
                             segmenter_image_size_px=settings.get("segmenter_image_size_px"))


def policy_config_of(settings: dict):
    """The network to train: the saved one on --resume, else the --init checkpoint's (a --config
    given with it must agree), else the --config preset; with --bump-input / --visit-input / --turn-input /
    --goal-depth-input / --free-space-input / --pose-input / --image-regions, that network taking the bump / the
    visit code / the turn code / the goal depth / the free space / the start-frame pose / the quadrant features; with
    --goal-heading-loss-coef above 0, with the goal-heading head; with --context, attending to that many steps; with
    --dropout, that dropout in training updates."""
    from dataclasses import replace

    from ovnav.policy.checkpoint import load_checkpoint
    from ovnav.policy.config import config_from_dict, preset

    if settings.get("policy_config"):
        return config_from_dict(settings["policy_config"], source="the run's config.json")
    added = {name: True for name in ("bump_input", "visit_input", "turn_input", "goal_depth_input",
                                     "free_space_input", "pose_input", "image_regions", "goal_heading_head")
             if settings.get(name)}
    if settings.get("context"):
        added["context"] = int(settings["context"])
    if settings.get("dropout") is not None:
        added["dropout"] = float(settings["dropout"])
    if not settings.get("init"):
        return replace(preset(settings["policy"]), **added).validate()
    init_config = load_checkpoint(settings["init"]).config
    if settings.get("policy") and preset(settings["policy"]) != init_config:
        raise UserError(f"--config {settings['policy']} differs from the network of --init {settings['init']}; "
                        "drop --config to fine-tune the checkpoint's own network")
    return replace(init_config, **added).validate()


def init_network(settings: dict):
    """The --init checkpoint's network, given the bump, visit, turn, goal-depth, free-space, pose and region inputs
    and the goal-heading head when the run asks for them (``with_bump_input``, ``with_visit_input``,
    ``with_turn_input``, ``with_goal_depth_input``, ``with_free_space_input``, ``with_pose_input``,
    ``with_image_regions``, ``with_goal_heading_head``)."""
    from ovnav.policy.checkpoint import load_checkpoint
    from ovnav.policy.model import (with_bump_input, with_free_space_input, with_goal_depth_input,
                                    with_goal_heading_head, with_image_regions, with_pose_input, with_turn_input,
                                    with_visit_input)

    model = load_checkpoint(settings["init"]).model
    if settings.get("bump_input") and not model.cfg.bump_input:
        model = with_bump_input(model)
    if settings.get("visit_input") and not model.cfg.visit_input:
        model = with_visit_input(model)
    if settings.get("turn_input") and not model.cfg.turn_input:
        model = with_turn_input(model)
    if settings.get("goal_depth_input") and not model.cfg.goal_depth_input:
        model = with_goal_depth_input(model)
    if settings.get("free_space_input") and not model.cfg.free_space_input:
        model = with_free_space_input(model)
    if settings.get("pose_input") and not model.cfg.pose_input:
        model = with_pose_input(model)
    if settings.get("image_regions") and not model.cfg.image_regions:
        model = with_image_regions(model)
    if settings.get("goal_heading_head") and not model.cfg.goal_heading_head:
        model = with_goal_heading_head(model)
    return model


def check_goal_heading(config: TrainConfig, policy_config, run_dir: Path) -> None:
    """A UserError when the goal-heading loss is on but the network has no head for it (a resumed run that started
    without the loss)."""
    if config.goal_heading_loss_coef > 0.0 and not policy_config.goal_heading_head:
        raise UserError(f"--goal-heading-loss-coef: the network of {run_dir} has no goal-heading head (the run started "
                        "with the loss off); resume it without the option, or start a new run with --init")


def _episodes_file(settings: dict, run_dir: Path, seed: int, is_main: bool) -> Path:
    if settings.get("episodes"):
        return Path(settings["episodes"])
    if not settings.get("scenes"):
        raise UserError("give --episodes FILE (platform episodes generate) or --scenes to generate them from")
    path = run_dir / "train_episodes.json.gz"
    if is_main and not path.exists():
        from ovnav.nav.episodes import save
        from ovnav.nav.generate import GenerateConfig, generate, scene_names

        episodes = generate(scene_names(settings["scenes"]), GenerateConfig(split="train", n=settings["n_episodes"],
                                                                            seed=seed, camera=settings["camera"]))
        save(path, episodes, "train", {"generated_by": "platform train", "scenes": settings["scenes"]})
    return path


def run(args: argparse.Namespace) -> int:
    import torch

    from ovnav.learning import distributed as D
    from ovnav.learning.envs import env_config_for, make_training_envs
    from ovnav.learning.ovsegdt_agent import OVSegDTAgent
    from ovnav.learning.trainer import Trainer

    if args.threads:
        torch.set_num_threads(args.threads)
    config, settings = resolve_run(args)
    ctx = D.init_distributed(args.device)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        episodes = _episodes_file(settings, args.out, config.seed, ctx.is_main)
        D.barrier(ctx)
        settings["episodes_used"] = str(episodes)
        agent_seed = config.seed
        torch.manual_seed(agent_seed)
        agent = OVSegDTAgent(policy_config_of(settings), encoder_weights=args.encoder_weights, device=ctx.device)
        check_goal_heading(config, agent.policy_config, args.out)
        if settings.get("init") and not args.resume:
            agent.network.load_state_dict(init_network(settings).state_dict())
        if settings.get("segmenter") not in (None, "gt"):
            agent.freeze_mask_encoder()
        if ctx.is_main:
            save_config(config, args.out / CONFIG_JSON, {
                **settings, "policy_config": agent.policy_config.to_dict(), "world_size": ctx.world_size,
                "ealm_lambda_mode": config.ealm_lambda_mode, **run_commands(settings, args.resume, sys.argv)})
        size = settings.get("image_size_px")
        env_config = env_config_for(episodes, settings["camera"], tuple(size) if size else None, settings["teacher"],
                                    agent.policy_config.text_encoder, goal_heading=config.goal_heading_loss_coef > 0)
        envs = make_training_envs(env_config, config.num_envs, seed=config.seed + 7919 * ctx.rank,
                                  in_process=args.in_process, wrap=env_wrapper(settings))
        try:
            masks = settings.get("segmenter") or "gt"
            meta = {"data": f"episodes {episodes} ({settings['camera']} camera, teacher {settings['teacher']}, "
                            f"{masks} goal masks)",
                    "run_dir": str(args.out), "ealm_lambda_mode": config.ealm_lambda_mode}
            if settings.get("init"):
                meta["init"] = settings["init"]
            trainer = Trainer(config, agent, envs, args.out, ctx, resume=args.resume,
                              progress=not args.no_progress, policy_metadata=meta)
            for note in trainer.notes:
                sys.stderr.write(note + "\n")
            last = trainer.train()
        finally:
            envs.close()
        if ctx.is_main:
            sr = last.get("train/success", float("nan"))
            emit({"run_dir": str(args.out), "updates": trainer.update, "env_steps": trainer.env_steps,
                  "last_update": last}, args.json,
                 f"{args.out}: {trainer.update} updates, {trainer.env_steps} env steps, "
                 f"train SR {sr:.3f} (last {config.reward_window} episodes)")
    finally:
        D.shutdown(ctx)
    return 0
