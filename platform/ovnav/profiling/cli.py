"""Latency and memory profile of the policy step, with Jetson Orin projections.

``platform profile [--policy P] --seg gt|yoloe|embedded --device cpu|cuda --dtype fp32|fp16|bf16
[--threads K] [--target T] --out DIR`` writes report.md, report.json and PNG plots;
``platform profile compare A.json B.json`` prints a diff table. On a Jetson the same command runs
with ``--device cuda --dtype fp16``; ``--threads`` limits the CPU to emulate a Jetson's cores.
"""

import argparse

from ovnav.console import emit, to_json
from ovnav.errors import UserError
from ovnav.profiling import devices, report
from ovnav.profiling.step_model import DTYPES, SEGMENTATION_SOURCES


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("action", nargs="?", choices=["compare"], help="'compare A.json B.json' diffs two reports")
    parser.add_argument("reports", nargs="*", help="with compare: the two report.json files")
    parser.add_argument("--policy", default="cpu-small", help="a preset name (random weights) or a checkpoint directory")
    parser.add_argument("--seg", choices=SEGMENTATION_SOURCES, default="gt", help="where goal masks come from")
    parser.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N")
    parser.add_argument("--dtype", choices=sorted(DTYPES), default="fp32", help="compute precision (autocast)")
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads (emulate a Jetson's cores); default: torch's")
    parser.add_argument("--target", choices=sorted(devices.TARGETS), action="append",
                        help="Jetson target to project onto (repeatable); default: all")
    parser.add_argument("--camera", default="ovon", help="camera profile whose resolution the frame has")
    parser.add_argument("--repeats", type=int, default=100, help="timed calls per component after warm-up")
    parser.add_argument("--warmup", type=int, default=10, help="untimed calls before timing")
    parser.add_argument("--image-weights", default=None, help="local SigLIP weights (file or dir); random weights without")
    parser.add_argument("--cache", choices=("window", "kv"), default="window",
                        help="policy cache: window (deployed default, exact) or kv (per-layer KV cache)")
    parser.add_argument("--no-onnx", action="store_true", help="skip the ONNX export, parity check and onnxruntime timing")
    parser.add_argument("--out", default=None, help="output directory (required unless compare)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def run(args: argparse.Namespace) -> int:
    if args.action == "compare":
        if len(args.reports) != 2:
            raise UserError("compare takes two report.json files: platform profile compare A.json B.json")
        a, b = (report.load(p) for p in args.reports)
        emit({"a": args.reports[0], "b": args.reports[1]}, args.json, report.compare(a, b))
        return 0
    if args.out is None:
        raise UserError("--out DIR is required: where report.md, report.json and the plots go")
    if args.device.startswith("cuda"):
        import torch

        if not torch.cuda.is_available():
            raise UserError(f"--device {args.device}: this torch build sees no CUDA device; use --device cpu")
    from ovnav.profiling.profiler import ProfileRequest, profile_policy

    req = ProfileRequest(
        policy=args.policy, seg=args.seg, device=args.device, dtype=args.dtype, threads=args.threads,
        targets=tuple(args.target or devices.TARGETS), camera=args.camera, repeats=args.repeats,
        warmup=args.warmup, image_weights=args.image_weights, onnx=not args.no_onnx, cache=args.cache,
    )
    result, samples = profile_policy(req)
    paths = report.write(result, args.out, samples)
    if args.json:
        print(to_json(result))
    else:
        print(paths[1].read_text().rstrip())
        print("wrote " + ", ".join(str(p) for p in paths))
    return 0
