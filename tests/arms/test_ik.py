from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.arms.errors import CollisionError, UnreachableError
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.ik import GraspPose
from unfold_towel.arms.model import CellModel
from unfold_towel.geometry import JointConfiguration, angle_between


def test_fk_ik_round_trip_on_random_reachable_poses(
    cell: CellModel, planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    """Poses from random collision-free configurations of the free arm, solved from where
    the arm is: at least 99% within 1 mm and 1 degree, the held arm never moving."""
    chain = cell.arms["right"]
    rng = np.random.default_rng(7)
    targets: list[GraspPose] = []
    while len(targets) < 150:
        q = cell.with_arm(q_hold, "right", rng.uniform(chain.lower, chain.upper))
        if planner.checker.is_clear(q):
            targets.append(GraspPose.from_tcp_pose(cell.tcp_pose(q, "right")))
    converged = 0
    for target in targets:
        try:
            q = planner.ik.solve(
                "right", GraspPose(target.position_in_base, target.approach_in_base), q_hold
            )
        except (UnreachableError, CollisionError):
            continue
        tcp = cell.tcp_pose(q, "right")
        assert np.array_equal(q[cell.arms["left"].q_indices], q_hold[cell.arms["left"].q_indices])
        assert chain.within_limits(q[chain.q_indices])
        assert planner.checker.is_clear(q)
        position_error = float(np.linalg.norm(tcp[:3, 3] - target.position_in_base))
        angle_error = angle_between(tcp[:3, 2], target.approach_in_base)
        converged += int(position_error <= 1e-3 and angle_error <= np.radians(1.0))
    assert converged / len(targets) >= 0.99


def test_preferred_roll_is_held_within_tolerance(
    cell: CellModel, planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    tcp = cell.tcp_pose(q_hold, "left")
    target = GraspPose.from_tcp_pose(tcp)
    q = planner.ik.solve("left", target, cell.home())
    residual = planner.ik.residual(q, "left", target)
    assert residual.roll_rad <= cell.config.planning.roll_tolerance_rad


def test_unreachable_target_raises_with_residual(
    planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    far = GraspPose(np.array([2.0, -0.4, 1.2]), np.array([1.0, 0.0, 0.0]))
    with pytest.raises(UnreachableError) as caught:
        planner.ik.solve("right", far, q_hold, restarts=2)
    assert caught.value.position_error_m > 0.5
    assert "unreachable: best residual" in str(caught.value)


def test_target_inside_the_table_raises_collision(
    planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    """1 cm above the table top: the TCP gets there, but the fingers break its clearance."""
    inside = GraspPose(np.array([0.05, -0.1, 1.01]), np.array([0.0, 0.0, -1.0]))
    with pytest.raises(CollisionError, match="table"):
        planner.ik.solve("right", inside, q_hold, restarts=4)
