"""Benchmarks: speed measured as ratios against a raw limit in the same run, never timed tests.

``platform bench NAME [options] [--json]``. Each benchmark module provides ``add_arguments`` and
``run`` like a top-level command; only the chosen one is imported.
"""

import argparse
import importlib

from ovnav.cli import HelpFormatter, _help_of

BENCHMARKS: dict[str, str] = {
    "render": "ovnav.sim.bench_render",
    "env": "ovnav.nav.bench_env",
    "policy": "ovnav.policy.bench_policy",
    "train": "ovnav.learning.bench_train",
    "seg": "ovnav.perception.bench_seg",
    "hal": "ovnav.hal.bench_hal",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = "benchmarks:\n" + "\n".join(
        f"  {name:<8} {_help_of(module)}" for name, module in BENCHMARKS.items()
    )
    parser.add_argument("benchmark", choices=sorted(BENCHMARKS), help="which benchmark to run")
    parser.add_argument("options", nargs=argparse.REMAINDER, help="the benchmark's own options (see NAME --help)")


def run(args: argparse.Namespace) -> int:
    module = importlib.import_module(BENCHMARKS[args.benchmark])
    parser = argparse.ArgumentParser(
        prog=f"platform bench {args.benchmark}",
        description=module.__doc__,
        formatter_class=HelpFormatter,
    )
    module.add_arguments(parser)
    return int(module.run(parser.parse_args(args.options)) or 0)
