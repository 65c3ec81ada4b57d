"""Inspect, initialise, export and average OVSegDT policies (info, init, export, from-run, average).

    platform policy info --config PRESET [--json]        parameters per component, total, trainable
    platform policy info --checkpoint DIR [--json]       the same plus the checkpoint's metadata
    platform policy init --config PRESET --out DIR       a randomly initialised checkpoint (seeded)
    platform policy export (--checkpoint DIR | --config PRESET) --out FILE.onnx [--n-envs N]
                                                         ONNX step graph, checked against PyTorch
    platform policy from-run RUN_DIR --out DIR [--weight-average]
                                                         a training run's latest checkpoint as a policy
    platform policy average DIR DIR ... [--weights W ...] --out DIR
                                                         the weighted mean of checkpoints' weights
"""

import argparse

from ovnav.console import emit
from ovnav.errors import UserError

UNUSED_TOKEN_ROWS = 32_000
"""The authors' code allocates a 32000 x d_model token table it never uses; the paper's "about 130M"
includes it (112.8M + 16.4M), this implementation does not."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", required=True)
    info = sub.add_parser("info", help="parameters per component, total and trainable")
    _source(info)
    info.add_argument("--json", action="store_true", help="print JSON")
    init = sub.add_parser("init", help="write a randomly initialised checkpoint")
    init.add_argument("--config", required=True, help="policy preset (see 'policy info')")
    init.add_argument("--out", required=True, help="checkpoint directory to write")
    init.add_argument("--seed", type=int, default=0, help="torch seed of the initialisation")
    init.add_argument("--json", action="store_true", help="print JSON")
    export = sub.add_parser("export", help="export the cached step graph to ONNX and check it")
    _source(export)
    export.add_argument("--out", required=True, help="output .onnx file")
    export.add_argument("--n-envs", type=int, default=1, help="batch of the example inputs (the axis is dynamic)")
    export.add_argument("--json", action="store_true", help="print JSON")
    from_run = sub.add_parser("from-run", help="a training run's latest checkpoint.pt as a policy directory")
    from_run.add_argument("run_dir", help="the run directory of 'platform train' (running or stopped)")
    from_run.add_argument("--out", required=True, help="policy directory to write")
    from_run.add_argument("--weight-average", action="store_true",
                          help="the run's weight average at that checkpoint (a --weight-ema run), not its weights")
    from_run.add_argument("--json", action="store_true", help="print JSON")
    average = sub.add_parser("average", help="the weighted mean of checkpoints of one network (a model soup)")
    average.add_argument("checkpoints", nargs="+", help="policy checkpoint directories (the same config)")
    average.add_argument("--weights", type=float, nargs="+", default=None,
                         help="one non-negative weight per checkpoint (default: equal)")
    average.add_argument("--out", required=True, help="policy directory to write")
    average.add_argument("--json", action="store_true", help="print JSON")
    stop = sub.add_parser("stop-offset", help="a copy of a checkpoint with its STOP logit raised by a fixed offset "
                                              "(choose it with 'platform eval --stop-margins'), its arrival STOP "
                                              "and its depth explorer set")
    stop.add_argument("checkpoint", help="policy checkpoint directory")
    stop.add_argument("--offset", type=float, required=True,
                      help="added to the actor's STOP logit (replaces the checkpoint's own offset; 0 removes it)")
    stop.add_argument("--arrival-stop-m", type=arrival_stop_arg, default=argparse.SUPPRESS, metavar="M|none",
                      help="the arrival STOP: STOP within M metres of where the goal was seen (PolicyConfig."
                           "arrival_stop_m; choose it with 'platform stop-sweep --arrival-stops'); none turns it "
                           "off; default: the checkpoint's own")
    stop.add_argument("--explore", choices=("on", "off"), default=None,
                      help="the depth explorer: frontier exploration on depth and odometry until the goal is first "
                           "seen (PolicyConfig.explore_until_seen); default: the checkpoint's own")
    stop.add_argument("--approach", choices=("on", "off"), default=None,
                      help="once the goal is seen, drive to where it was seen on the depth explorer's map instead of "
                           "the network (PolicyConfig.approach_seen_goal; off on predicted masks); default: the "
                           "checkpoint's own")
    stop.add_argument("--out", required=True, help="policy directory to write")
    stop.add_argument("--json", action="store_true", help="print JSON")


def arrival_stop_arg(text: str) -> float | None:
    """``--arrival-stop-m``: a distance > 0 in metres, or ``none`` (off)."""
    from ovnav.nav.stop_offset import parse_arrivals

    try:
        values = parse_arrivals(text)
    except UserError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    if len(values) != 1:
        raise argparse.ArgumentTypeError(f"{text!r}: give one distance in metres (e.g. 1.0) or none")
    return values[0]


def _source(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--config", help="policy preset: ovsegdt-siglip, ovsegdt-lite0, cpu-small, tiny")
    group.add_argument("--checkpoint", help="policy checkpoint directory")


def _model(args: argparse.Namespace):
    from ovnav.policy.checkpoint import load_checkpoint
    from ovnav.policy.model import build_policy

    if getattr(args, "checkpoint", None):
        checkpoint = load_checkpoint(args.checkpoint)
        return checkpoint.model, checkpoint.metadata
    import torch

    torch.manual_seed(getattr(args, "seed", 0))
    return build_policy(args.config), None


def _info(args: argparse.Namespace) -> int:
    from ovnav.policy.checkpoint import load_checkpoint
    from ovnav.policy.model import parameter_counts

    metadata = None
    if args.checkpoint:
        checkpoint = load_checkpoint(args.checkpoint)
        config, metadata = checkpoint.config, checkpoint.metadata
    else:
        from ovnav.policy.config import preset

        config = preset(args.config)
    counts = parameter_counts(config)
    report = {
        "config": args.config or args.checkpoint,
        "image_encoder": config.image_encoder,
        "text_encoder": config.text_encoder,
        "parameters": counts["components"],
        "total": counts["total"],
        "trainable": counts["trainable"],
        "frozen": counts["frozen"],
        "total_with_authors_unused_token_table": counts["total"] + UNUSED_TOKEN_ROWS * config.d_model,
        "config_fields": config.to_dict(),
    }
    if metadata is not None:
        report["metadata"] = metadata
    regions = " with regions" if config.image_regions else ""
    lines = [f"{report['config']}: image {config.image_encoder} ({config.image_feature_dim}-d{regions}), "
             f"text {config.text_encoder} "
             f"({config.text_dim}-d), d_model {config.d_model}, {config.n_layers} layers x {config.n_heads} heads"]
    lines += [f"  {name:<46} {n:>12,}" for name, n in counts["components"].items()]
    lines += [f"  {'total':<46} {counts['total']:>12,}", f"  {'trainable':<46} {counts['trainable']:>12,}"]
    emit(report, args.json, "\n".join(lines))
    return 0


def _init(args: argparse.Namespace) -> int:
    from ovnav.policy.checkpoint import save_checkpoint

    model, _ = _model(args)
    path = save_checkpoint(args.out, model, steps=0, data="untrained (random initialisation)", seed=args.seed)
    emit({"checkpoint": path, "config": args.config, "seed": args.seed}, args.json, f"wrote {path}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from ovnav.policy.export import check_onnx, export_onnx

    if args.n_envs < 1:
        raise UserError(f"--n-envs must be >= 1 (got {args.n_envs})")
    model, _ = _model(args)
    path = export_onnx(model, args.out, args.n_envs)
    max_abs_diff = check_onnx(model, path, n_envs=max(2, args.n_envs))
    ok = max_abs_diff <= 1e-4
    emit({"onnx": path, "max_abs_diff": max_abs_diff, "tolerance": 1e-4, "ok": ok}, args.json,
         f"wrote {path}; onnxruntime vs PyTorch over {model.cfg.context + 5} steps: max |diff| {max_abs_diff:.2e}"
         + ("" if ok else " (above 1e-4!)"))
    return 0 if ok else 1


def _from_run(args: argparse.Namespace) -> int:
    from ovnav.learning.run_policy import policy_from_run

    path, metadata = policy_from_run(args.run_dir, args.out, args.weight_average)
    what = " (the weight average)" if args.weight_average else ""
    emit({"checkpoint": path, **metadata}, args.json,
         f"wrote {path}{what}: {metadata['algorithm']} after {metadata['updates']} updates, "
         f"{metadata['steps']} env steps")
    return 0


def _average(args: argparse.Namespace) -> int:
    from ovnav.policy.checkpoint import save_checkpoint
    from ovnav.policy.soup import average_checkpoints

    model, metadata = average_checkpoints(args.checkpoints, args.weights)
    path = save_checkpoint(args.out, model, **metadata)
    shares = ", ".join(f"{s['weight']:.3f} x {s['path']}" for s in metadata["averaged_from"])
    emit({"checkpoint": path, **metadata}, args.json, f"wrote {path}: {shares}")
    return 0


def _stop_offset(args: argparse.Namespace) -> int:
    from ovnav.policy.checkpoint import GENERATED_METADATA, load_checkpoint, save_checkpoint
    from ovnav.policy.model import with_stop_logit_offset

    source = load_checkpoint(args.checkpoint)
    arrival = getattr(args, "arrival_stop_m", source.config.arrival_stop_m)  # left out: the checkpoint's own
    explore = source.config.explore_until_seen if args.explore is None else args.explore == "on"
    approach = source.config.approach_seen_goal if args.approach is None else args.approach == "on"
    model = with_stop_logit_offset(source.model, args.offset, arrival, explore, approach)  # validated via the config
    kept = {k: v for k, v in source.metadata.items() if k not in GENERATED_METADATA}
    history = [*kept.pop("stop_logit_offsets", []), {"offset": args.offset, "from": str(source.path),
                                                      "previous": source.config.stop_logit_offset,
                                                      "arrival_stop_m": arrival,
                                                      "previous_arrival_stop_m": source.config.arrival_stop_m,
                                                      "explore_until_seen": explore,
                                                      "previous_explore_until_seen": source.config.explore_until_seen,
                                                      "approach_seen_goal": approach,
                                                      "previous_approach_seen_goal": source.config.approach_seen_goal,
                                                      "commit": source.metadata.get("commit")}]
    path = save_checkpoint(args.out, model, **kept, stop_logit_offsets=history)
    rule = "" if arrival is None else f", the arrival STOP at {arrival:g} m"
    explorer = (", the depth explorer on" if explore else "") + (", the approach on" if approach else "")
    emit({"checkpoint": path, "stop_logit_offset": args.offset, "arrival_stop_m": arrival,
          "explore_until_seen": explore, "approach_seen_goal": approach}, args.json,
         f"wrote {path}: the weights of {source.path} with STOP's logit raised by {args.offset:g}{rule}{explorer}")
    return 0


def run(args: argparse.Namespace) -> int:
    return {"info": _info, "init": _init, "export": _export, "from-run": _from_run,
            "average": _average, "stop-offset": _stop_offset}[args.action](args)
