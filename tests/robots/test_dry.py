"""The dry-run devices follow trajectories in the cell's time and command no device."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.configs.cell import CellConfig
from unfold_towel.errors import SafetyError
from unfold_towel.geometry import JointConfiguration
from unfold_towel.robots.dry import DryArm, DryGripper, VirtualClock, dry_cell
from unfold_towel.robots.interface import MotionStatus
from unfold_towel.robots.safety import GuardedArm
from unfold_towel.robots.sim.backend import SimArm, SimGripper, SimWorld, sim_cell


def test_a_dry_arm_follows_its_trajectory_in_the_clock_and_ends_at_its_goal(
    config: CellConfig, planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    chain = planner.cell.arms["right"]
    clock = VirtualClock()
    arm = DryArm("right", chain.home.copy(), clock)
    goal = chain.home + np.array([0.4, -0.3, 0.2, 0.0, 0.1, 0.0])
    trajectory = planner.plan_move("right", goal, q_hold, "test")
    motion = arm.execute(trajectory)
    assert motion.status is MotionStatus.RUNNING
    clock.sleep(trajectory.duration_s / 2)
    halfway = arm.joint_state()
    expected, _ = trajectory.at_time(trajectory.duration_s / 2)
    np.testing.assert_allclose(halfway.position, expected)
    assert np.linalg.norm(halfway.velocity) > 0.01
    assert motion.wait(trajectory.duration_s) is MotionStatus.SUCCEEDED
    state = arm.joint_state()
    np.testing.assert_allclose(state.position, goal, atol=1e-6)
    assert not np.any(state.velocity)
    assert arm.commanded == [trajectory]


def test_a_dry_gripper_believes_what_it_was_told() -> None:
    gripper = DryGripper(VirtualClock(), held=False)
    assert gripper.close().status is MotionStatus.SUCCEEDED
    assert gripper.holding()
    gripper.open()
    assert not gripper.holding()
    assert gripper.commanded == ["close", "open"]


def test_the_dry_twin_of_a_sim_cell_sends_the_backend_nothing_and_stays_guarded(
    config: CellConfig,
    planner: GraspPlanner,
    q_hold: JointConfiguration,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    reached: list[str] = []
    monkeypatch.setattr(SimArm, "execute", lambda self, t: reached.append("execute"))
    monkeypatch.setattr(SimGripper, "close", lambda self: reached.append("close"))
    monkeypatch.setattr(SimGripper, "open", lambda self: reached.append("open"))
    world = SimWorld(config, planner.cell, q_hold, seed=3)
    dry = dry_cell(sim_cell(world), planner.cell, config.safety)
    assert dry.grippers["left"].holding()
    assert not dry.grippers["right"].holding()
    # The finger gap read from the real gripper once, for the task's first decision.
    assert dry.grippers["left"].opening_m() == world.opening("left") > 0.0
    assert isinstance(dry.arms["right"], GuardedArm)
    chain = planner.cell.arms["right"]
    trajectory = planner.plan_move("right", chain.home + 0.2, q_hold, "test")
    dry.arms["right"].execute(trajectory).wait(trajectory.duration_s + 1.0)
    dry.grippers["right"].close()
    dry.grippers["left"].open()
    np.testing.assert_allclose(dry.arms["right"].joint_state().position, chain.home + 0.2)
    np.testing.assert_allclose(world.joint_state("right").position, chain.home)  # unmoved
    assert world.holding("left")
    with pytest.raises(SafetyError, match="starts"):  # the safety layer still judges
        dry.arms["right"].execute(trajectory)
    assert reached == []
