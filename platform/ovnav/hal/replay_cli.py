"""Re-run a policy on a recording and report how often it agrees with the recorded actions.

    platform replay run.mcap --policy expert-free-policy-dir [--json]

The recording drives (its observations, goal masks and motion, through the same navigation loop);
at every recorded step the policy sees what the robot saw and its action is compared with the
action that was taken. Reports overall and per-action agreement and the confusion matrix. A
recording cut short (killed process) is replayed up to its last complete chunk.
"""

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from ovnav.console import emit
from ovnav.hal.policies import Decision
from ovnav.sim.actions import Action


class AgreementPolicy:
    """Wraps a policy: asks it at each recorded step, but returns the recorded action so the replay follows the log."""

    def __init__(self, inner):
        self.inner = inner
        self.name = f"replay({inner.name})"
        self.text_encoder = inner.text_encoder
        self.pairs: list[tuple[int, int]] = []

    def reset(self, goal_text: str) -> None:
        self.inner.reset(goal_text)

    def act(self, obs: dict[str, Any]) -> Decision:
        mine = self.inner.act(obs)
        recorded = Action(obs["recorded.action"])
        self.pairs.append((int(recorded), int(mine.action)))
        return Decision(recorded, mine.probs, mine.value)

    def report(self) -> dict[str, Any]:
        if not self.pairs:
            return {"steps": 0, "agreement": None}
        pairs = np.array(self.pairs)
        n = int(max(pairs.max() + 1, 4))
        confusion = np.zeros((n, n), int)
        np.add.at(confusion, (pairs[:, 0], pairs[:, 1]), 1)
        per_action = {Action(a).name: round(float(confusion[a, a] / confusion[a].sum()), 3)
                      for a in range(n) if confusion[a].sum()}
        return {"steps": len(self.pairs), "agreement": round(float(np.trace(confusion) / len(self.pairs)), 3),
                "per_recorded_action": per_action, "confusion_recorded_x_policy": confusion.tolist()}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", type=Path, help="an MCAP recording from 'platform run --record'")
    parser.add_argument("--policy", default=None, help="a policy directory or shipped policy name")
    parser.add_argument("--segmenter", default=None, help="recompute goal masks (embedded, yoloe); default: recorded")
    parser.add_argument("--segmenter-weights", type=Path, default=None)
    parser.add_argument("--image-size", default=None, metavar="WxH",
                        help="resize the recorded frames (and masks) to W x H pixels, the policy's frame size")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")


def run(args: argparse.Namespace) -> int:
    from ovnav.hal.policies import build_policy
    from ovnav.hal.replay_robot import ReplayRobot
    from ovnav.hal.run_cli import masks_are_predicted, navigate

    robot = ReplayRobot(args.log)
    predicted = masks_are_predicted(args.segmenter or "recorded", robot)
    policy = AgreementPolicy(build_policy(args.policy, robot, args.seed, predicted_masks=predicted))
    run_args = argparse.Namespace(backend="replay", scene=None, segmenter=args.segmenter,
                                  segmenter_weights=args.segmenter_weights, record=None,
                                  max_steps=10**9, quiet=True, topdown=None, image_size=args.image_size)
    navigate(run_args, robot, policy, robot.goals())
    report = {"log": str(args.log), "policy": policy.inner.name, "recorded_steps": len(robot.steps),
              "recording_complete": robot.recording.complete, **policy.report()}
    if not robot.recording.complete:
        report["truncated_reason"] = robot.recording.truncated_reason
    text = (f"{args.log}: {report['steps']} steps, agreement {report['agreement']} with {policy.inner.name}; "
            f"per recorded action {report.get('per_recorded_action')}"
            + ("" if robot.recording.complete else f" (recording truncated: {robot.recording.truncated_reason})"))
    emit(report, args.json, text)
    return 0
