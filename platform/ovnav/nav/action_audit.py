"""Auditing a policy's actions against a teacher's labels on the policy's own states.

DAgger trains on exactly this: a teacher labels the states the student visits. When a student fails,
the audit says how: ``platform eval --audit-teacher expert`` has the teacher label every state of
every episode (the env's ``info["teacher_action"]``), and each ``EpisodeResult.action_audit`` holds
an (A, A) count matrix, row = the teacher's label, column = the action the policy took (the order of
``ovnav.sim.actions.Action``: STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT[, LOOK_UP, LOOK_DOWN]).
``summarise_audit`` pools the matrices and reports the shares that showed the session-3 policy's
failure (turning in place in 91 % of its steps, where 90 % of the labels were turns too).
"""

from typing import Any

import numpy as np

from ovnav.sim.actions import Action

TURNS = (int(Action.TURN_LEFT), int(Action.TURN_RIGHT))


def new_matrix(n_actions: int) -> np.ndarray:
    """An empty (A, A) int64 count matrix."""
    return np.zeros((n_actions, n_actions), np.int64)


def summarise_audit(matrices: list[Any]) -> dict[str, Any] | None:
    """Pooled (A, A) counts of the audited episodes and their shares; None when none was audited.

    ``agreement``: the share of steps where the policy did what the teacher said; ``policy_share`` and
    ``teacher_share``: per action name, the share of steps the policy took it / the teacher labelled it;
    ``policy_turn_share`` / ``teacher_turn_share``: the two turns together.
    """
    given = [np.asarray(m, np.int64) for m in matrices if m is not None]
    if not given:
        return None
    total = np.sum(given, axis=0)
    steps = int(total.sum())  # every episode acts at least once
    names = [Action(i).name for i in range(total.shape[0])]
    taken, labelled = total.sum(axis=0) / steps, total.sum(axis=1) / steps
    return {
        "steps": steps,
        "matrix": total.tolist(),
        "agreement": float(np.trace(total) / steps),
        "policy_share": {n: float(v) for n, v in zip(names, taken)},
        "teacher_share": {n: float(v) for n, v in zip(names, labelled)},
        "policy_turn_share": float(taken[list(TURNS)].sum()),
        "teacher_turn_share": float(labelled[list(TURNS)].sum()),
    }
