"""What each grasp of a simulated episode really caught: for ``bench episodes`` only.

An episode's end says whether the towel was unfolded, not which grasp failed
and why. Read from the simulation's ground truth at each check after a grasp
made while a corner is held, and again when the spread check takes its frame, these
records split the per-grasp odds into their factors: did the free gripper take
a corner next to the held one, did it take that corner alone or with a layer
of cloth lying behind it (a corner that is a tip over a layer is the likeliest
corner perception names, and fingers reaching it from behind pass through
that layer), did the holder pinch a second sheet with its own corner (then no
grasp opens the towel), and did the towel then hang open. The pipeline never sees them.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np
from unfold_towel.frame import DepthFrame
from unfold_towel.robots.sim.backend import NEIGHBOUR_WITHIN_M, SimWorld, neighbouring
from unfold_towel.tasks import true_targets
from unfold_towel.tasks.observe import TaskObserver
from unfold_towel.tasks.records import Candidate, StepRecord
from unfold_towel.tasks.states import State, Transition
from unfold_towel.tasks.unfold import UnfoldTask

NEAR_MISS_M = 0.10
"""Cloth pinched within this of a corner, beyond NEIGHBOUR_WITHIN_M, is a near miss:
spread, a towel held a few centimetres from its corner looks much like one held by it,
and a grasp there found the corner's region but not the corner."""


@dataclass
class GraspTruth:
    at_corner: bool
    """The free gripper pinches a corner next to the one the holder pinches."""
    sheets: int
    """Separate sheets of cloth the free gripper pinches (see ``Judgement.sheets_held``)."""
    holder_sheets: int
    """The same for the holder: a second sheet pinched with the held corner keeps the
    towel from opening whatever the free gripper takes."""
    target: str
    """What the task aimed at (``target_kind``)."""
    checked: str = ""
    """The state the task's check after the grasp went to (handover, spread, taut, release)."""
    opened: bool | None = None
    """Ground truth when the spread check after this grasp took its frame: the towel
    unfolded. None when no spread check followed. Judged then, not when the check ends:
    a check that turns the spread down lets go in the same turn of the loop."""
    believed: bool | None = None
    """The spread check found the towel unfolded. None when no spread check followed."""
    failed: tuple[str, ...] = ()
    """The tests of the spread check that turned it down (``SpreadCheck.failed``)."""
    cloth_in_arms: int | None = None
    """Cloth vertices inside the arms' collision envelopes when the spread check took its
    frame (None: no check). The simulated cloth does not collide with the arms, so it
    can hang through a link where real cloth would drape over it; the check leaves out
    points near the arms as the robot's own, and with them that cloth."""
    aimed_m: float | None = None
    """On the unfolded towel, from the cloth nearest the target, when it was planned, to
    the nearest corner next to the held one (None: the holder held no corner)."""
    caught_m: float | None = None
    """The same for the cloth the free gripper pinched: a grasp aimed within
    NEIGHBOUR_WITHIN_M of the corner that caught cloth farther off missed in the reach,
    not in the choice of target."""


class GraspTally(TaskObserver):
    def __init__(self, world: SimWorld) -> None:
        self.world = world
        self.task: UnfoldTask | None = None
        self.grasps: list[GraspTruth] = []
        self._aimed_m: float | None = None

    def planned(self, step: StepRecord) -> None:
        task = self.task
        if task is not None and step.target is not None:
            held = self.world.judge().corners_held[task.holder]
            aimed = self.world.nearest_vertex(step.target.point_in_base)
            self._aimed_m = self.world.from_neighbours_m(held, [aimed])

    def transition(self, transition: Transition) -> None:
        task = self.task
        if task is None:
            return
        if transition.source is State.RETREAT and transition.target is State.CHECK:
            if task.phase != "unfold":
                return
            judgement = self.world.judge()
            free, holder = judgement.corners_held[task.free], judgement.corners_held[task.holder]
            self.grasps.append(
                GraspTruth(
                    neighbouring(free, holder),
                    judgement.sheets_held[task.free],
                    judgement.sheets_held[task.holder],
                    target_kind(task.steps[-1].target),
                    aimed_m=self._aimed_m,
                    caught_m=self.world.from_neighbours_m(
                        holder, self.world.cloth.pinched(task.free)
                    ),
                )
            )
        elif transition.source is State.CHECK and self.grasps and not self.grasps[-1].checked:
            self.grasps[-1].checked = transition.target.value
        elif (
            transition.source is State.VERIFY
            and transition.target is not State.VERIFY
            and self.grasps
            and self.grasps[-1].believed is None
        ):
            self.grasps[-1].believed = transition.target is State.DONE
            check = task.steps[-1].spread
            if check is not None:
                self.grasps[-1].failed = check.failed

    def captured(self, frame: DepthFrame) -> None:
        task = self.task
        if task is None or task.state is not State.VERIFY or not self.grasps:
            return
        if self.grasps[-1].opened is None:
            self.grasps[-1].opened = self.world.judge().unfolded
            self.grasps[-1].cloth_in_arms = cloth_in_arms(self.world)


def cloth_in_arms(world: SimWorld) -> int:
    """How many cloth vertices lie inside the arms' collision envelopes now."""
    inside = world.cell.arm_distance(world.q, world.cloth.vertices()) <= 0.0
    return int(np.count_nonzero(inside))


def target_kind(candidate: Candidate | None) -> str:
    """A corner in view by its group (``perception.corners.GROUPS``), else "lowest_point",
    "true_corner" (``true_targets``) or "mapped" (a target topology placed on the
    unfolded towel)."""
    if candidate is None:
        return ""
    if candidate.source.startswith(true_targets.SOURCE):
        return "true_corner"
    if candidate.corner_group is not None:
        return candidate.corner_group
    return "lowest_point" if candidate.source.startswith("lowest point") else "mapped"


def summarise_grasps(grasps: list[GraspTruth]) -> dict[str, Any]:
    """Counts over grasps: handovers to the lowest point aside, how many took a
    neighbouring corner, alone or with another sheet, and how many of those opened;
    and the same per kind of target."""
    return {
        **_counts(grasps),
        "by_target": {
            kind: _counts([g for g in grasps if g.target == kind])
            for kind in sorted({g.target for g in grasps})
        },
    }


def _counts(grasps: list[GraspTruth]) -> dict[str, Any]:
    for_corner = [g for g in grasps if g.checked != State.HANDOVER.value]
    at_corner = [g for g in for_corner if g.at_corner]
    alone = [g for g in at_corner if g.sheets == 1]
    more = [g for g in at_corner if g.sheets > 1]
    both_alone = [g for g in alone if g.holder_sheets == 1]
    turned_down = [g for g in for_corner if g.opened and g.believed is False]
    aimed = [g for g in for_corner if g.aimed_m is not None and g.aimed_m <= NEIGHBOUR_WITHIN_M]
    return {
        "made": len(grasps),
        "handovers": len(grasps) - len(for_corner),
        "for_a_corner": len(for_corner),
        "at_a_neighbouring_corner": len(at_corner),
        "corner_alone": len(alone),
        "corner_with_another_sheet": len(more),
        "opened_corner_alone": sum(bool(g.opened) for g in alone),
        "opened_corner_with_another_sheet": sum(bool(g.opened) for g in more),
        "holder_with_another_sheet": sum(g.holder_sheets > 1 for g in for_corner),
        "both_corners_alone": len(both_alone),
        "opened_both_corners_alone": sum(bool(g.opened) for g in both_alone),
        "opened_elsewhere": sum(bool(g.opened) for g in for_corner if not g.at_corner),
        "opened_turned_down": len(turned_down),
        "opened_turned_down_by": dict(
            sorted(Counter(test for g in turned_down for test in g.failed).items())
        ),
        "opened_turned_down_with_cloth_in_arms": sum(bool(g.cloth_in_arms) for g in turned_down),
        "checked_with_cloth_in_arms": sum(bool(g.cloth_in_arms) for g in for_corner),
        "aimed_at_a_neighbouring_corner": len(aimed),
        "aimed_there_caught_elsewhere": sum(not g.at_corner for g in aimed),
        "near_misses": sum(
            not g.at_corner and g.caught_m is not None and g.caught_m <= NEAR_MISS_M
            for g in for_corner
        ),
    }


def describe_grasps(grasps: tuple[GraspTruth, ...]) -> str:
    """One episode's tally for its progress line, so that a run stopped early still
    shows where its grasps went."""
    counts = _counts(list(grasps))
    return (
        f"{plural(counts['made'], 'grasp')} ({plural(counts['handovers'], 'handover')}, "
        f"{counts['at_a_neighbouring_corner']} at a corner, "
        f"{counts['corner_with_another_sheet']} of them with another sheet, "
        f"{counts['holder_with_another_sheet']} with another sheet at the holder, "
        f"{counts['opened_corner_alone'] + counts['opened_corner_with_another_sheet']} opened, "
        f"{counts['opened_turned_down']} of all opened turned down by the check"
        f"{_by_test(counts['opened_turned_down_by'])}, "
        f"{counts['checked_with_cloth_in_arms']} checked with cloth through an arm, "
        f"{counts['aimed_at_a_neighbouring_corner']} aimed at a corner, "
        f"{plural(counts['near_misses'], 'near miss')})"
    )


def _by_test(by: dict[str, int]) -> str:
    """The tests that turned open spreads down, as " (step 1, uneven 2)"; "" for none."""
    return f" ({', '.join(f'{test} {n}' for test, n in by.items())})" if by else ""


def plural(count: int, noun: str) -> str:
    """A count with its noun, for progress lines that a person reads."""
    if count == 1:
        return f"{count} {noun}"
    return f"{count} {noun}es" if noun.endswith("s") else f"{count} {noun}s"
