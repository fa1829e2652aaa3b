"""The safety layer refuses each kind of bad trajectory before the backend sees it."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pytest
from unfold_towel.arms.model import ArmChain, CellModel
from unfold_towel.arms.trajectory import ArmTrajectory, plan_segment
from unfold_towel.configs.cell import CellConfig
from unfold_towel.errors import SafetyError
from unfold_towel.geometry import FloatArray
from unfold_towel.robots.interface import JointState, MotionStatus
from unfold_towel.robots.safety import GuardedArm


@dataclass
class _Done:
    status: MotionStatus = MotionStatus.SUCCEEDED
    message: str = ""

    def wait(self, timeout_s: float) -> MotionStatus:
        return self.status

    def cancel(self) -> None:
        self.status = MotionStatus.CANCELLED


@dataclass
class RecordingArm:
    """A backend that records what reaches it and moves nothing."""

    name: str
    position: FloatArray
    velocity: FloatArray = field(default_factory=lambda: np.zeros(6))
    received: list[ArmTrajectory] = field(default_factory=list)
    stopped: int = 0

    def joint_state(self) -> JointState:
        return JointState(self.position.copy(), self.velocity.copy(), 0.0)

    def execute(self, trajectory: ArmTrajectory) -> _Done:
        self.received.append(trajectory)
        return _Done()

    def stop(self) -> None:
        self.stopped += 1


START = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])


def _guarded(cell: CellModel, config: CellConfig) -> tuple[GuardedArm, RecordingArm]:
    fake = RecordingArm("right", START.copy())
    return GuardedArm(fake, cell, config.safety), fake  # type: ignore[arg-type]


def _move(chain: ArmChain, goal: FloatArray, start: FloatArray = START) -> ArmTrajectory:
    return ArmTrajectory("right", chain.joint_names, (plan_segment(chain, "test", start, goal),))


def test_a_trajectory_within_every_limit_reaches_the_backend_unchanged(
    cell: CellModel, config: CellConfig
) -> None:
    arm, fake = _guarded(cell, config)
    chain = cell.arms["right"]
    trajectory = _move(chain, START + np.array([0.3, 0.1, -0.1, 0.0, 0.2, 0.0]))
    motion = arm.execute(trajectory)
    assert motion.status is MotionStatus.SUCCEEDED
    assert fake.received == [trajectory]


@pytest.mark.parametrize(
    ("quantity", "widen"),
    [
        ("velocity", {"max_velocity": 3.0}),
        ("acceleration", {"max_acceleration": 3.0}),
        ("jerk", {"max_jerk": 3.0}),
    ],
)
def test_a_trajectory_beyond_a_dynamic_limit_is_refused(
    cell: CellModel, config: CellConfig, quantity: str, widen: dict[str, float]
) -> None:
    """Planned for a chain with one limit tripled, so that limit is exceeded on the way."""
    arm, fake = _guarded(cell, config)
    chain = cell.arms["right"]
    loose = replace(chain, **{key: getattr(chain, key) * k for key, k in widen.items()})
    trajectory = _move(loose, START + np.array([1.5, 0.0, 0.0, 0.0, 0.0, 0.0]))
    with pytest.raises(SafetyError, match=f"{quantity} limits of right_shoulder_pan_joint"):
        arm.execute(trajectory)
    assert fake.received == []


def test_a_trajectory_beyond_a_position_limit_is_refused(
    cell: CellModel, config: CellConfig
) -> None:
    arm, fake = _guarded(cell, config)
    chain = cell.arms["right"]
    loose = replace(chain, upper=chain.upper + 1.0)
    goal = START.copy()
    goal[1] = chain.upper[1] + 0.5  # shoulder lift beyond its +1.0 rad stop
    with pytest.raises(SafetyError, match="position limits of right_shoulder_lift_joint"):
        arm.execute(_move(loose, goal))
    assert fake.received == []


def test_a_trajectory_leaving_the_workspace_is_refused(cell: CellModel, config: CellConfig) -> None:
    arm, fake = _guarded(cell, config)
    chain = cell.arms["right"]
    goal = START.copy()
    goal[0] = 3.0  # the pan swings the arm behind the stand, past the box's back wall
    with pytest.raises(SafetyError, match="outside the workspace box"):
        arm.execute(_move(chain, goal))
    assert fake.received == []


def test_a_trajectory_not_starting_where_the_arm_is_is_refused(
    cell: CellModel, config: CellConfig
) -> None:
    arm, fake = _guarded(cell, config)
    chain = cell.arms["right"]
    elsewhere = START + 0.01
    with pytest.raises(SafetyError, match="replan from the present state"):
        arm.execute(_move(chain, elsewhere + 0.2, start=elsewhere))
    fake.velocity = np.full(6, 0.1)
    with pytest.raises(SafetyError, match="still moving"):
        arm.execute(_move(chain, START + 0.2))
    assert fake.received == []


def test_a_trajectory_for_the_other_arm_is_refused(cell: CellModel, config: CellConfig) -> None:
    arm, fake = _guarded(cell, config)
    left = cell.arms["left"]
    trajectory = ArmTrajectory(
        "left", left.joint_names, (plan_segment(left, "test", START, START + 0.1),)
    )
    with pytest.raises(SafetyError, match="is for left joints"):
        arm.execute(trajectory)
    assert fake.received == []
