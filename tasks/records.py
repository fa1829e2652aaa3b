"""What a run of the unfolding task leaves behind: per step what was seen and done, and
the outcome. Values only; the report writes them, the benchmark scores them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from unfold_towel.arms.grasp_plan import GraspPlan
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray
from unfold_towel.tasks.infer import Inference
from unfold_towel.tasks.spread import SpreadCheck
from unfold_towel.tasks.states import State, Transition


@dataclass
class Candidate:
    """A point to grasp, in the base frame, and why it was chosen."""

    point_in_base: FloatArray
    corner_distance_m: float | None
    """On the unfolded towel, to the nearest neighbouring corner (None: lowest point)."""
    side_length_m: float | None
    """The estimated side that ends at that corner."""
    along_m: float | None
    """How far from the held corner the point lies on the unfolded towel."""
    source: str
    shortest_side_m: float | None = None
    """The shortest that side may be, which the spread check holds the grippers' distance
    to: the estimate itself where a mapping measured the towel; where only its hang did,
    the short side of the longest towel (MAX_ASPECT) with that diagonal, since a side
    taken for a square's is far too long for a long towel held at its short side."""
    handover: bool = False
    """The lowest point: once held, the other gripper lets go (a new corner is held)."""
    corner_group: str | None = None
    """For a corner in view, perception's group for it (``perception.corners.GROUPS``)."""


@dataclass
class StepRecord:
    """What one unfolding step saw, decided and did: the report's material."""

    index: int
    phase: str
    frame: DepthFrame | None = None
    inference: Inference | None = None
    candidates: list[Candidate] = field(default_factory=list)
    plan: GraspPlan | None = None
    target: Candidate | None = None
    """The candidate ``plan`` grasps."""
    spread: SpreadCheck | None = None
    spread_frame: DepthFrame | None = None
    taut_frame: DepthFrame | None = None
    grasp_pixel: tuple[float, float] = (0.0, 0.0)
    grasp_point: FloatArray | None = None
    outcome: str = ""


@dataclass
class Outcome:
    state: State
    exit_code: int
    reason: str
    regrasps: int
    steps: list[StepRecord]
    transitions: list[Transition]
    duration_s: float


def summary(outcome: Outcome, seed: int | None) -> dict[str, Any]:
    return {
        "result": outcome.state.value,
        "exit_code": outcome.exit_code,
        "reason": outcome.reason,
        "seed": seed,
        "regrasps": outcome.regrasps,
        "steps": len(outcome.steps),
        "duration_s": round(outcome.duration_s, 3),
        "transitions": [t.to_dict() for t in outcome.transitions],
    }
