"""Carrying a held object so that the other arm can reach a point on it.

Two arms side by side on a stand reach each other's working space badly: a
point on what one gripper holds, high and close to that gripper, puts the
other arm's wrist against the holder's gripper or folds it onto its own
forearm. Moving the holder a little (lower, out towards the camera, across to
the other arm's side) often turns that into an easy grasp. The object is taken
to move rigidly with the holder's TCP, which for something hanging is true
once it has settled again; the caller waits for that and looks again before
grasping, so this only decides where to carry it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from unfold_towel.arms.errors import PlanningError
from unfold_towel.arms.grasp_plan import GraspPlan, GraspPlanner
from unfold_towel.arms.ik import GraspPose
from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.configs.cell import ArmName
from unfold_towel.geometry import FloatArray, JointConfiguration, view_axes

CARRY_OFFSETS_M: tuple[tuple[float, float, float], ...] = (
    (-0.1, 0.0, 0.0),
    (-0.2, 0.0, 0.0),
    (-0.1, 0.1, 0.0),
    (-0.1, 0.0, 0.15),
    (-0.1, 0.0, -0.15),
    (0.0, 0.1, 0.0),
    (0.0, 0.0, 0.1),
    (-0.2, 0.1, 0.1),
)
"""Holder TCP displacements to try, in order, as (up, towards the camera, towards the
free arm's side): small and lowering first, since the towel's top is what is out of
reach."""


@dataclass(frozen=True)
class Carry:
    holder_trajectory: ArmTrajectory
    offset_m: FloatArray
    """The holder's TCP displacement in the base frame."""
    point_in_base: FloatArray
    """The point to grasp, where it will be once carried."""
    grasp: GraspPlan
    """The free arm's grasp of it, planned from the carried configuration."""


def plan_carry(
    planner: GraspPlanner,
    holder: ArmName,
    q: JointConfiguration,
    points: Sequence[FloatArray],
    approaches: Callable[[FloatArray], list[FloatArray]],
    max_drop_m: float = np.inf,
) -> Carry:
    """The first displacement (of :data:`CARRY_OFFSETS_M`, no lower than ``max_drop_m``)
    that the holder can make, keeping its orientation, after which the other arm can
    grasp one of ``points`` (in order of preference) carried along."""
    model = planner.cell
    config = model.config
    free: ArmName = "right" if holder == "left" else "left"
    q = np.asarray(q, dtype=np.float64)
    tcp = model.tcp_pose(q, holder)
    towards, lateral = view_axes(tcp[:3, 3], config.camera.pose_in_base.xyz)
    free_base = model.frame_pose(q, config.arms[free].base_link)[:3, 3]
    side = lateral if (free_base - tcp[:3, 3]) @ lateral >= 0.0 else -lateral
    up = np.array([0.0, 0.0, 1.0])
    failure = "no displacement within the allowed drop"
    for rise, out, across in CARRY_OFFSETS_M:
        if -rise > max_drop_m:
            continue
        offset = rise * up + out * towards + across * side
        try:
            move = planner.plan_to_pose(
                holder, GraspPose(tcp[:3, 3] + offset, tcp[:3, 2], tcp[:3, 1]), q, "carry"
            )
        except PlanningError as error:
            failure = f"the {holder} arm cannot carry by {np.round(offset, 2).tolist()}: {error}"
            continue
        carried = model.with_arm(q, holder, move.segments[-1].goal)
        moved = model.tcp_pose(carried, holder)[:3, 3] - tcp[:3, 3]
        for point in points:
            target = np.asarray(point, dtype=np.float64) + moved
            for approach in approaches(target):
                try:
                    grasp = planner.plan(free, GraspPose(target, approach), carried)
                except PlanningError as error:
                    failure = str(error)
                    continue
                return Carry(move, moved, target, grasp)
    raise PlanningError(f"no carry brings a target within reach (last: {failure})")
