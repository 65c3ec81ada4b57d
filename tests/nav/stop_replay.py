"""Shared check of the STOP-rule tests: a checkpoint with a rule set plays out as the replay of a run without it."""

import json

import pytest

from ovnav.cli import main
from ovnav.nav.metrics import EpisodeResult


def check_eval_matches(policy, episodes, n: int, max_steps: int, expected: list[EpisodeResult], out) -> None:
    """Evaluate ``policy`` on the first ``n`` of ``episodes`` (``max_steps`` each, records to ``out``) and check each
    episode ends as ``expected`` says (steps, success, STOP, collisions, path and SPL)."""
    assert main(["eval", "--policy", str(policy), "--episodes", str(episodes), "--n", str(n), "--max-steps",
                 str(max_steps), "--json", str(out), "--pictures", "0", "--quiet"]) == 0
    got = [EpisodeResult.from_dict(e) for e in json.loads(out.read_text())["episodes"]]
    assert len(got) == len(expected)
    for g, e in zip(got, expected):
        assert (g.steps, g.success, g.stopped, g.collisions) == (e.steps, e.success, e.stopped, e.collisions)
        assert g.path_m == pytest.approx(e.path_m) and g.spl == pytest.approx(e.spl)
