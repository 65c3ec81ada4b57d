"""The ``platform`` command line: one entry point whose subcommands load lazily.

Each subcommand lives in its own module, which provides::

    def add_arguments(parser: argparse.ArgumentParser) -> None
    def run(args: argparse.Namespace) -> int             # the exit status

Only the chosen subcommand's module is imported, so ``platform scenes list`` never pays for torch.
"""

import argparse
import importlib
import sys

from ovnav.errors import UserError

COMMANDS: dict[str, str] = {
    "scenes": "ovnav.scenes.cli",
    "render": "ovnav.sim.render_cli",
    "episodes": "ovnav.nav.episodes_cli",
    "eval": "ovnav.nav.eval_cli",
    "compare": "ovnav.nav.compare_cli",
    "compare-runs": "ovnav.nav.compare_runs_cli",
    "stop-sweep": "ovnav.nav.stop_sweep_cli",
    "policy": "ovnav.policy.cli",
    "train": "ovnav.learning.train_cli",
    "plot": "ovnav.learning.plot_cli",
    "experiment": "ovnav.learning.experiment_cli",
    "run": "ovnav.hal.run_cli",
    "replay": "ovnav.hal.replay_cli",
    "calibrate": "ovnav.perception.calibrate_cli",
    "profile": "ovnav.profiling.cli",
    "bench": "ovnav.bench",
}


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps docstring layout and appends ``(default: X)`` to options whose help does not state one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text or action.default in (None, False, argparse.SUPPRESS) or not action.option_strings:
            return text
        return f"{text} (default: %(default)s)"


def _top_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="platform",
        description="Open-vocabulary object-goal navigation on an iRobot Create 3: MuJoCo simulation, "
        "OVSegDT policies trained with EALM, and the same loop on the real robot.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="commands:\n"
        + "\n".join(f"  {name:<12} {_help_of(module)}" for name, module in COMMANDS.items())
        + "\n\nRun 'platform COMMAND --help' for a command's options.",
    )
    parser.add_argument("command", nargs="?", help="one of: " + ", ".join(COMMANDS))
    return parser


def _help_of(module_name: str) -> str:
    """The first line of a command module's docstring, read without importing it."""
    spec = importlib.util.find_spec(module_name)
    if spec is None or spec.origin is None:
        return "(not installed)"
    with open(spec.origin, encoding="utf-8") as f:
        source = f.read()
    for quote in ('"""', "'''"):
        if source.lstrip().startswith(quote):
            return source.lstrip()[3:].split("\n", 1)[0].strip().rstrip(".")
    return ""


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``), run the subcommand and return its exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        _top_parser().print_help()
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        sys.stderr.write(f"error: unknown command '{name}'; choose one of: {', '.join(COMMANDS)}\n")
        return 2
    module = importlib.import_module(COMMANDS[name])
    parser = argparse.ArgumentParser(
        prog=f"platform {name}",
        description=module.__doc__,
        formatter_class=HelpFormatter,
    )
    module.add_arguments(parser)
    args = parser.parse_args(rest)
    try:
        return int(module.run(args) or 0)
    except UserError as err:
        sys.stderr.write(f"error: {err}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130
