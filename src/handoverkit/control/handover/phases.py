"""The spine's phases and the transitions between them, as data.

Every phase change a flow makes goes through `HandoverSpine.enter` (or `step`), which checks it
against `TRANSITIONS`; the monitors may end any phase (`ENDED`) and stop any moving one
(`BACK_OFF`), so those two are allowed from everywhere and not written in each row.
"""
from __future__ import annotations

from enum import Enum

from handoverkit.control.robots.base import Indicator


class Phase(str, Enum):
    # the pick, the same for both directions
    PERCEIVE = "perceive"
    REACH = "reach"
    SETTLE = "settle"
    APPROACH = "approach"
    CLOSE = "close"
    LIFT = "lift"
    CONFIRM_HOLD = "confirm_hold"
    # human-to-robot: the giver lets go, the robot takes the object home and to the goal
    WAIT_RELEASE = "wait_release"
    LET_GO = "let_go"
    RETREAT = "retreat"
    HOLD_HOME = "hold_home"
    CARRY = "carry"
    DELIVER = "deliver"
    # robot-to-human: the robot presents the object, the receiver takes it, the robot goes home
    PRESENT = "present"
    WAIT_TAKE = "wait_take"
    OPEN = "open"
    BACK_OUT = "back_out"
    GO_HOME = "go_home"
    # an unreachable grasp: the person puts the object into the waiting hand
    HAND_IN = "hand_in"
    # another try: open, back out of the grasp, go home, perceive again
    RETRY = "retry"
    RETRY_BACK_OUT = "retry_back_out"
    RETRY_HOME = "retry_home"
    # the force on the person passed the limit
    BACK_OFF = "back_off"
    ENDED = "ended"


_RETRY_FROM = (Phase.REACH, Phase.SETTLE, Phase.APPROACH, Phase.HAND_IN, Phase.CLOSE, Phase.LIFT, Phase.CONFIRM_HOLD,
               Phase.WAIT_RELEASE, Phase.LET_GO, Phase.RETREAT, Phase.HOLD_HOME, Phase.CARRY)

TRANSITIONS: dict[Phase, frozenset[Phase]] = {
    Phase.PERCEIVE: frozenset({Phase.REACH, Phase.HAND_IN, Phase.PERCEIVE}),
    Phase.REACH: frozenset({Phase.SETTLE}),
    Phase.SETTLE: frozenset({Phase.APPROACH}),
    Phase.APPROACH: frozenset({Phase.CLOSE}),
    Phase.CLOSE: frozenset({Phase.LIFT, Phase.CONFIRM_HOLD}),
    Phase.LIFT: frozenset({Phase.CONFIRM_HOLD}),
    Phase.CONFIRM_HOLD: frozenset({Phase.WAIT_RELEASE, Phase.PRESENT}),
    Phase.WAIT_RELEASE: frozenset({Phase.LET_GO}),
    Phase.LET_GO: frozenset({Phase.RETREAT}),
    Phase.RETREAT: frozenset({Phase.HOLD_HOME}),
    Phase.HOLD_HOME: frozenset({Phase.CARRY}),
    Phase.CARRY: frozenset({Phase.DELIVER}),
    Phase.DELIVER: frozenset(),
    Phase.PRESENT: frozenset({Phase.WAIT_TAKE, Phase.OPEN}),
    Phase.WAIT_TAKE: frozenset({Phase.OPEN}),
    Phase.OPEN: frozenset({Phase.BACK_OUT}),
    Phase.BACK_OUT: frozenset({Phase.GO_HOME}),
    Phase.GO_HOME: frozenset(),
    Phase.HAND_IN: frozenset({Phase.CLOSE}),
    Phase.RETRY: frozenset({Phase.RETRY_BACK_OUT}),
    Phase.RETRY_BACK_OUT: frozenset({Phase.RETRY_HOME}),
    Phase.RETRY_HOME: frozenset({Phase.PERCEIVE}),
    Phase.BACK_OFF: frozenset(),
    Phase.ENDED: frozenset(),
}
for _phase in _RETRY_FROM:
    TRANSITIONS[_phase] |= {Phase.RETRY}


def allowed(src: Phase, dst: Phase) -> bool:
    """Whether the spine may go from `src` to `dst` (the monitors' ENDED and BACK_OFF included)."""
    if dst is Phase.ENDED:
        return True
    if dst is Phase.BACK_OFF:
        return src not in (Phase.BACK_OFF, Phase.ENDED)
    return dst in TRANSITIONS[src]


# The robot's indicator in each phase; every phase not named here shows MOVING.
INDICATOR = {Phase.PERCEIVE: Indicator.READY, Phase.WAIT_RELEASE: Indicator.WAITING_FOR_HUMAN,
             Phase.WAIT_TAKE: Indicator.WAITING_FOR_HUMAN,
             Phase.HAND_IN: Indicator.WAITING_FOR_HUMAN, Phase.BACK_OFF: Indicator.STOPPED,
             Phase.ENDED: Indicator.STOPPED}

# Phases in which the hold is sensed from the hand's state (the object is believed in the hand).
HOLDING = frozenset({Phase.CONFIRM_HOLD, Phase.WAIT_RELEASE, Phase.LET_GO, Phase.RETREAT, Phase.HOLD_HOME,
                     Phase.CARRY, Phase.DELIVER, Phase.PRESENT, Phase.WAIT_TAKE})

# Phases whose moves go toward the person's hand; a force still on the person after the arm gave
# way there ends the try (`YIELD_BEFORE_ABORT_S`).
TOWARD_PERSON = frozenset({Phase.REACH, Phase.SETTLE, Phase.APPROACH, Phase.HAND_IN})
# Human-to-robot phases with the hand closed: a force still on the person after the arm gave way
# there is the hand itself holding the person (a finger caught between the jaws): it opens.
CLOSED_ON = frozenset({Phase.CLOSE, Phase.LIFT, Phase.CONFIRM_HOLD, Phase.WAIT_RELEASE, Phase.LET_GO, Phase.RETREAT,
                       Phase.HOLD_HOME, Phase.CARRY})
