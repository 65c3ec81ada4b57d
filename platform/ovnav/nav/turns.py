"""How long the robot has been turning on the spot: a code a policy can read (not in the paper).

The scanning teachers (``ovnav.nav.frontier``) turn at most a full circle (12 turns of 30 deg) where they stand
before they drive on, but a student reading only its last actions spins for several circles when it does not see
the way on (up to 55 turns in a row on dev_unseen). ``TurnCount.observe(prev_action, bumped)`` once per step, with
the step's previous-action token (``ovnav.sim.actions.prev_action_token``: 0 at the episode start) and bump flag,
returns a code in ``range(CODES)``: the number of turns since the robot last moved forward (a forward move that was
not blocked) or the episode began, bucketed by ``TURN_EDGES``. A blocked forward move keeps the count: the robot
has not left the spot. It reads the actions alone, so the simulator and every robot backend give the same code.
"""

from bisect import bisect_right

from ovnav.sim.actions import EPISODE_START_TOKEN, Action, prev_action_token

TURN_EDGES = (1, 3, 6, 9, 12, 18)
"""Turn counts at which the code steps up: 0, 1-2, 3-5, 6-8, 9-11, 12-17 (a full circle), 18 and more."""
CODES = len(TURN_EDGES) + 1
TURN_TOKENS = frozenset({prev_action_token(Action.TURN_LEFT), prev_action_token(Action.TURN_RIGHT)})
FORWARD_TOKEN = prev_action_token(Action.MOVE_FORWARD)


def turn_code(turns: int) -> int:
    """A count of turns on the spot -> its code in ``range(CODES)``."""
    if turns < 0:
        raise ValueError(f"turns must be >= 0, got {turns}")
    return bisect_right(TURN_EDGES, turns)


class TurnCount:
    """The turns since the last forward move of one episode."""

    def __init__(self) -> None:
        self.turns = 0

    def reset(self) -> None:
        self.turns = 0

    def observe(self, prev_action: int, bumped: int) -> int:
        """The step's code from its previous-action token and whether that action was a blocked forward move."""
        if prev_action == EPISODE_START_TOKEN or (prev_action == FORWARD_TOKEN and not bumped):
            self.turns = 0
        elif prev_action in TURN_TOKENS:
            self.turns += 1
        return turn_code(self.turns)
