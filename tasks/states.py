"""The unfolding task's states and the only transitions allowed between them.

One unfolding step is CAPTURE, INFER, PLAN, REACH, CLOSE, RETREAT, CHECK. A
grasp believed to be the neighbouring corner then goes SPREAD, STRETCH, VERIFY. A grasp
on a side short of the corner goes TAUT (that side drawn taut between the
grippers, so the rest of it hangs free) and VIEW (a frame of it), then
RELEASE, RETURN and back to CAPTURE as a regrasp, or NOT_UNFOLDED once the last
grasp the regrasp limit allows is let go. A grasp of the lowest point
(the corner acquisition, or a regrasp when nothing near a corner is reachable)
goes HANDOVER (the other gripper lets go), RETURN (that arm home) and PRESENT
(the new holder lifts the towel to the hold pose). When no target is within the
free arm's reach, TURN first: the holder's wrist turns the towel half a revolution
about the vertical, bringing the far side to the free arm, and the step starts over.
A regrasp TURNs too, after RETURN: the towel falls back into much the same hang once
let go, and its other face offers other points than the ones that failed.
A hang the cell made itself (after PRESENT) is first turned to the face to unfold
from: CAPTURE and TURN three times, a still view each a sixth of a revolution of the
wrist apart, then TURN back to the view whose likeliest corner looks most like one
(the widest of those; ``tasks/scan.py``), unless it is the last.
A dry run ends PLANNED at the first capture after a pretended command.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class State(Enum):
    START = "start"
    CAPTURE = "capture"
    INFER = "infer"
    PLAN = "plan"
    REACH = "reach"
    CLOSE = "close"
    RETREAT = "retreat"
    CHECK = "check"
    HANDOVER = "handover"
    TURN = "turn"
    CARRY = "carry"
    TAUT = "taut"
    VIEW = "view"
    PRESENT = "present"
    SPREAD = "spread"
    STRETCH = "stretch"
    VERIFY = "verify"
    RELEASE = "release"
    RETURN = "return"
    DONE = "done"
    PLANNED = "planned"
    NOT_UNFOLDED = "not_unfolded"
    ABORTED = "aborted"


TERMINAL = frozenset({State.DONE, State.PLANNED, State.NOT_UNFOLDED, State.ABORTED})

TRANSITIONS: dict[State, frozenset[State]] = {
    State.START: frozenset({State.CAPTURE, State.ABORTED}),
    State.CAPTURE: frozenset(
        {State.INFER, State.CAPTURE, State.TURN, State.PLANNED, State.ABORTED}
    ),
    State.INFER: frozenset({State.PLAN, State.CAPTURE, State.NOT_UNFOLDED, State.ABORTED}),
    State.PLAN: frozenset(
        {State.REACH, State.CARRY, State.TURN, State.NOT_UNFOLDED, State.ABORTED}
    ),
    State.TURN: frozenset({State.CAPTURE, State.ABORTED}),
    State.CARRY: frozenset({State.CAPTURE, State.ABORTED}),
    State.REACH: frozenset({State.CLOSE, State.ABORTED}),
    State.CLOSE: frozenset({State.RETREAT, State.ABORTED}),
    State.RETREAT: frozenset({State.CHECK, State.ABORTED}),
    State.CHECK: frozenset(
        {State.SPREAD, State.TAUT, State.HANDOVER, State.RELEASE, State.ABORTED}
    ),
    State.TAUT: frozenset({State.VIEW, State.ABORTED}),
    State.VIEW: frozenset({State.RELEASE, State.VIEW, State.PLANNED, State.ABORTED}),
    State.HANDOVER: frozenset({State.RETURN, State.ABORTED}),
    State.PRESENT: frozenset({State.CAPTURE, State.ABORTED}),
    State.SPREAD: frozenset({State.STRETCH, State.VERIFY, State.RELEASE, State.ABORTED}),
    State.STRETCH: frozenset({State.VERIFY, State.STRETCH, State.ABORTED}),
    State.VERIFY: frozenset(
        {State.DONE, State.RELEASE, State.HANDOVER, State.VERIFY, State.PLANNED, State.ABORTED}
    ),
    State.RELEASE: frozenset({State.RETURN, State.ABORTED}),
    State.RETURN: frozenset(
        {State.CAPTURE, State.PLAN, State.PRESENT, State.TURN, State.NOT_UNFOLDED, State.ABORTED}
    ),
    State.DONE: frozenset(),
    State.PLANNED: frozenset(),
    State.NOT_UNFOLDED: frozenset(),
    State.ABORTED: frozenset(),
}


@dataclass(frozen=True)
class Transition:
    """One logged step of the machine: when, from where to where, and why."""

    time_s: float
    source: State
    target: State
    reason: str
    step: int

    def to_dict(self) -> dict[str, object]:
        return {
            "time_s": round(self.time_s, 3),
            "from": self.source.value,
            "to": self.target.value,
            "reason": self.reason,
            "step": self.step,
        }
