"""Carrying the held towel into the free arm's reach."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from unfold_towel.arms.carry import plan_carry
from unfold_towel.arms.errors import PlanningError
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.ik import GraspPose
from unfold_towel.configs.cell import CellConfig
from unfold_towel.geometry import FloatArray, JointConfiguration
from unfold_towel.tasks.approach import approach_directions

HIGH_NEAR_HOLDER = np.array([0.554, -0.041, 1.228])
"""A towel corner seen in simulation 17 cm below gripper A: the right arm's wrist folds
onto its forearm or meets the left gripper from every approach."""


def _approaches(config: CellConfig) -> Callable[[FloatArray], list[FloatArray]]:
    camera = config.camera.pose_in_base.xyz
    return lambda point: approach_directions(point, camera)


def _reachable(
    planner: GraspPlanner, config: CellConfig, q: JointConfiguration, point: FloatArray
) -> bool:
    for approach in approach_directions(point, config.camera.pose_in_base.xyz):
        try:
            planner.plan("right", GraspPose(point, approach), q)
        except PlanningError:
            continue
        return True
    return False


def test_a_point_out_of_reach_is_carried_into_it(
    config: CellConfig, planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    assert not _reachable(planner, config, q_hold, HIGH_NEAR_HOLDER)
    carry = plan_carry(planner, "left", q_hold, [HIGH_NEAR_HOLDER], _approaches(config))
    cell = planner.cell
    before = cell.tcp_pose(q_hold, "left")
    q_carried = cell.with_arm(q_hold, "left", carry.holder_trajectory.segments[-1].goal)
    after = cell.tcp_pose(q_carried, "left")
    # The holder moved by the offset and kept its orientation, so the towel hangs as before.
    np.testing.assert_allclose(after[:3, 3] - before[:3, 3], carry.offset_m, atol=1e-9)
    np.testing.assert_allclose(after[:3, :3], before[:3, :3], atol=2e-3)
    assert carry.offset_m[2] < 0.0  # lowered: the towel's top was what was out of reach
    np.testing.assert_allclose(carry.point_in_base, HIGH_NEAR_HOLDER + carry.offset_m)
    grasp = carry.grasp.waypoint("grasp")
    np.testing.assert_allclose(
        cell.tcp_pose(grasp.q, "right")[:3, 3], carry.point_in_base, atol=5e-3
    )
    # The grasp was planned with the holder already carried.
    np.testing.assert_allclose(
        grasp.q[cell.arms["left"].q_indices], q_carried[cell.arms["left"].q_indices]
    )
    assert _reachable(planner, config, q_carried, carry.point_in_base)


def test_a_carry_never_lowers_the_towel_past_the_allowed_drop(
    config: CellConfig, planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    with pytest.raises(PlanningError, match="no carry brings a target within reach"):
        plan_carry(
            planner,
            "left",
            q_hold,
            [HIGH_NEAR_HOLDER],
            _approaches(config),
            max_drop_m=0.0,
        )
