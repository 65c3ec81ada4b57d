"""The action temperature of a command that acts with a checkpoint: ``--sample`` / ``--temperature T``.

0 is greedy (the argmax), 1 draws from the policy's distribution, values in between keep to the
likeliest actions but can leave a loop that the argmax repeats. Torch-free, so CLIs stay quick to load;
``ovnav.policy.navigator.choose_action`` applies it.
"""

import argparse

from ovnav.errors import UserError


def add_temperature_arguments(parser: argparse.ArgumentParser, seeded_by: str) -> None:
    """``--sample`` and ``--temperature T`` for a command that acts with a checkpoint (greedy without either)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--sample", action="store_true",
                       help=f"a trained policy draws each action from its distribution (seeded by {seeded_by}) "
                            "instead of taking the most likely one; the same as --temperature 1")
    group.add_argument("--temperature", type=float, default=None, metavar="T",
                       help="a trained policy draws each action from softmax(logits / T) (seeded as with "
                            "--sample): below 1 it keeps to its likeliest actions but can leave a loop that "
                            "the greedy argmax repeats; 0 is greedy (the default)")


def temperature_from_args(args: argparse.Namespace) -> float:
    """The action temperature that ``add_temperature_arguments``' flags ask for (0 = greedy)."""
    temperature = 1.0 if args.sample else (args.temperature or 0.0)
    if temperature < 0:
        raise UserError(f"--temperature {args.temperature}: give 0 (greedy) or a positive temperature, e.g. 0.5")
    return temperature
