from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.arms.bench import is_reachable, limit_violation, sample_grasp_target
from unfold_towel.arms.errors import CollisionError
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.ik import GraspPose
from unfold_towel.arms.model import CellModel
from unfold_towel.arms.trajectory import ArmTrajectory, plan_segment
from unfold_towel.geometry import JointConfiguration


def test_grasp_plan_reaches_every_waypoint_safely(
    cell: CellModel, planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    rng = np.random.default_rng(11)
    planned = 0
    for _ in range(60):
        target = sample_grasp_target(cell, rng)
        if not is_reachable(planner, "right", target, q_hold):
            continue
        try:
            plan = planner.plan("right", target, q_hold)
        except CollisionError:
            continue
        planned += 1
        assert [w.label for w in plan.waypoints] == ["approach", "pregrasp", "grasp", "retreat"]
        grasp = cell.tcp_pose(plan.waypoint("grasp").q, "right")
        assert np.linalg.norm(grasp[:3, 3] - target.position_in_base) <= 1e-3
        pregrasp = cell.tcp_pose(plan.waypoint("pregrasp").q, "right")[:3, 3]
        assert np.linalg.norm(pregrasp - target.position_in_base) == pytest.approx(
            cell.config.planning.pregrasp_distance_m, abs=2e-3
        )
        chain = cell.arms["right"]
        assert np.allclose(plan.trajectory.start, q_hold[chain.q_indices])
        assert limit_violation(chain, plan.trajectory) == 0.0
        samples = plan.trajectory.sample(1000.0)
        for q_arm in samples.position[::20]:
            assert planner.checker.is_clear(cell.with_arm(q_hold, "right", q_arm))
        if planned == 2:
            break
    assert planned == 2


def test_trajectory_through_the_other_arm_is_refused(
    cell: CellModel, planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    """Both ends are clear, but swinging the pan joint sweeps the right arm through the
    left arm's base; the swept-path check must catch it."""
    chain = cell.arms["right"]
    start = np.array([0.0, -0.3, 0.0, -1.57, 0.0, 0.0])
    goal = start.copy()
    goal[0] = 3.0
    for q_arm in (start, goal):
        assert planner.checker.is_clear(cell.with_arm(q_hold, "right", q_arm))
    trajectory = ArmTrajectory(
        "right", chain.joint_names, (plan_segment(chain, "swing", start, goal),)
    )
    with pytest.raises(CollisionError, match=r"collides at t = "):
        planner._check_path("right", cell.with_arm(q_hold, "right", start), trajectory)


def _no_other_way_home(planner: GraspPlanner, monkeypatch: pytest.MonkeyPatch) -> None:
    """Straight home and every back-off collide, as beside the stand they can."""

    def collides(*_: object, **__: object) -> ArmTrajectory:
        raise CollisionError("right trajectory to home", "right_wrist_2_link", "table")

    monkeypatch.setattr(planner, "plan_move", collides)
    monkeypatch.setattr(planner, "plan_to_pose", collides)


def test_an_arm_with_no_other_way_home_goes_back_the_way_it_came(
    cell: CellModel,
    planner: GraspPlanner,
    q_hold: JointConfiguration,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    grasp = planner.plan(
        "right",
        GraspPose(np.array([0.54, 0.027, 1.107]), np.array([0.87, 0.5, 0.0])),
        q_hold,
    )
    came_by = [segment.start for segment in grasp.trajectory.segments]
    q_end = cell.with_arm(q_hold, "right", grasp.trajectory.goal)
    _no_other_way_home(planner, monkeypatch)
    with pytest.raises(CollisionError):
        planner.plan_home("right", q_end)
    back = planner.plan_home("right", q_end, came_by)
    assert {segment.label for segment in back.segments} == {"retrace"}
    # The same joint-space lines, run the other way, ending where the arm started.
    visited = [segment.goal for segment in back.segments]
    assert np.allclose(visited, came_by[::-1])
    assert np.allclose(back.goal, q_hold[cell.arms["right"].q_indices])


def test_the_way_back_is_checked_again(
    cell: CellModel,
    planner: GraspPlanner,
    q_hold: JointConfiguration,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The swing through the left arm's base, run backwards, is refused like forwards."""
    start = np.array([0.0, -0.3, 0.0, -1.57, 0.0, 0.0])
    goal = start.copy()
    goal[0] = 3.0
    _no_other_way_home(planner, monkeypatch)
    with pytest.raises(CollisionError, match="retrace collides"):
        planner.plan_home("right", cell.with_arm(q_hold, "right", goal), [start])
