"""The action temperature: greedy at 0, softmax(logits / T) draws otherwise, seeded; its CLI flags."""

import argparse
import math

import pytest
import torch

from ovnav.errors import UserError
from ovnav.policy.navigator import choose_action
from ovnav.policy.temperature import add_temperature_arguments, temperature_from_args


def draw_share(logits: torch.Tensor, temperature: float, n: int = 20_000, seed: int = 0) -> float:
    generator = torch.Generator().manual_seed(seed)
    return sum(choose_action(logits, temperature, generator) == 1 for _ in range(n)) / n


def test_zero_is_the_argmax_and_positive_temperatures_draw_from_the_tempered_softmax():
    logits = torch.tensor([0.0, math.log(3.0)])  # softmax: 0.25, 0.75
    generator = torch.Generator().manual_seed(0)
    assert all(choose_action(logits, 0.0, generator) == 1 for _ in range(50))
    assert abs(draw_share(logits, 1.0) - 0.75) < 0.01  # sd of the share: 0.003
    assert abs(draw_share(logits, 0.5) - 0.9) < 0.01  # softmax(2 logits) = 1/10, 9/10
    assert abs(draw_share(logits, 2.0) - math.sqrt(3) / (1 + math.sqrt(3))) < 0.01  # 0.634


def test_draws_are_seeded():
    logits = torch.tensor([0.1, 0.5, -0.2, 0.3])
    runs = [[choose_action(logits, 0.7, generator) for _ in range(200)]
            for generator in (torch.Generator().manual_seed(4), torch.Generator().manual_seed(4))]
    assert runs[0] == runs[1] and len(set(runs[0])) == 4


def parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_temperature_arguments(parser, seeded_by="--seed")
    return parser.parse_args(argv)


def test_flags():
    assert temperature_from_args(parse([])) == 0.0
    assert temperature_from_args(parse(["--sample"])) == 1.0
    assert temperature_from_args(parse(["--temperature", "0.3"])) == 0.3
    with pytest.raises(SystemExit):
        parse(["--sample", "--temperature", "0.3"])
    with pytest.raises(UserError, match="--temperature -0.5"):
        temperature_from_args(parse(["--temperature", "-0.5"]))
