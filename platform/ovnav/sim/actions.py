"""The discrete navigation actions (HM3D-OVON / the OVSegDT paper) and their sizes.

Values are the policy's action indices. The policy's previous-action input encodes ``0`` for
"episode start" and ``action + 1`` otherwise (``prev_action_token``).
"""

from enum import IntEnum

FORWARD_STEP_M = 0.25
TURN_STEP_DEG = 30.0
TILT_STEP_DEG = 30.0


class Action(IntEnum):
    STOP = 0
    MOVE_FORWARD = 1
    TURN_LEFT = 2
    TURN_RIGHT = 3
    LOOK_UP = 4
    LOOK_DOWN = 5


NAV_ACTIONS: tuple[Action, ...] = (Action.STOP, Action.MOVE_FORWARD, Action.TURN_LEFT, Action.TURN_RIGHT)
"""The four actions of the benchmark; ``LOOK_UP``/``LOOK_DOWN`` are an option (camera tilt)."""

EPISODE_START_TOKEN = 0


def prev_action_token(action: Action | int | None) -> int:
    """The previous-action embedding index: 0 at episode start, else ``action + 1``."""
    return EPISODE_START_TOKEN if action is None else int(action) + 1
