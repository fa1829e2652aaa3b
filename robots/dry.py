"""The dry-run backend: devices that plan-follow in the cell's time but command nothing.

A dry run must be safe on the real cell's config, so its arms and grippers hold
no reference to any driver: they are built from one reading of the joint state
and gripper state (or from the configured hold, for a recorded frame) and from
then on only pretend, in the cell's clock, so that the task, the safety layer
and the preview see the run as it would go. Every command is kept in
:attr:`DryArm.commanded` and :attr:`DryGripper.commanded` for the report and
the tests. Only the camera is real (or a recorded frame): looking moves nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from unfold_towel.arms.model import CellModel
from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.configs.cell import ArmName, SafetyConfig
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray
from unfold_towel.robots.interface import (
    Arm,
    Cell,
    Clock,
    Gripper,
    JointState,
    MotionStatus,
    Wrench,
)
from unfold_towel.robots.safety import GuardedArm


@dataclass
class DryMotion:
    """A pretended motion: running until the clock passes its end."""

    clock: Clock
    end_s: float
    cancelled: bool = False

    @property
    def status(self) -> MotionStatus:
        if self.cancelled:
            return MotionStatus.CANCELLED
        return MotionStatus.SUCCEEDED if self.clock.now() >= self.end_s else MotionStatus.RUNNING

    @property
    def message(self) -> str:
        return "cancelled" if self.cancelled else ""

    def wait(self, timeout_s: float) -> MotionStatus:
        self.clock.sleep(max(0.0, min(timeout_s, self.end_s - self.clock.now())))
        return self.status

    def cancel(self) -> None:
        if self.status is MotionStatus.RUNNING:
            self.cancelled = True


@dataclass
class DryArm:
    """An arm that follows its trajectories only in its own joint state."""

    name: ArmName
    position: FloatArray
    clock: Clock
    commanded: list[ArmTrajectory] = field(default_factory=list)
    _following: tuple[ArmTrajectory, float, DryMotion] | None = None

    def joint_state(self) -> JointState:
        now = self.clock.now()
        if self._following is None:
            return JointState(self.position.copy(), np.zeros_like(self.position), now)
        trajectory, start_s, motion = self._following
        position, velocity = trajectory.at_time(now - start_s)
        if motion.status is not MotionStatus.RUNNING:
            self.position, self._following = position, None
            velocity = np.zeros_like(position)
        return JointState(position, velocity, now)

    def execute(self, trajectory: ArmTrajectory) -> DryMotion:
        self.joint_state()  # settle any finished motion first
        self.commanded.append(trajectory)
        motion = DryMotion(self.clock, self.clock.now() + trajectory.duration_s)
        self._following = (trajectory, self.clock.now(), motion)
        return motion

    def wrench(self) -> Wrench:
        """A dry run holds nothing: its gripper feels no load."""
        return Wrench(np.zeros(3), np.zeros(3), self.clock.now())

    def stop(self) -> None:
        state = self.joint_state()
        if self._following is not None:
            self._following[2].cancel()
        self.position, self._following = state.position, None


@dataclass
class DryGripper:
    """A gripper that believes what it was last told: closed on something once closed."""

    clock: Clock
    held: bool
    gap_m: float = 0.0
    """The finger gap read from the real gripper when the dry cell was made; 0 (one layer
    as far as anyone knows) after a pretended close, which holds nothing real."""
    commanded: list[str] = field(default_factory=list)

    def open(self) -> DryMotion:
        self.commanded.append("open")
        self.held = False
        return DryMotion(self.clock, self.clock.now())

    def close(self) -> DryMotion:
        self.commanded.append("close")
        self.held, self.gap_m = True, 0.0
        return DryMotion(self.clock, self.clock.now())

    def holding(self) -> bool:
        return self.held

    def opening_m(self) -> float:
        return self.gap_m


@dataclass
class RecordedCamera:
    """The same recorded frame at every capture, stamped with the clock."""

    frame: DepthFrame
    clock: Clock

    def capture(self, timeout_s: float) -> DepthFrame:
        return replace(self.frame, stamp_s=self.clock.now())


@dataclass
class VirtualClock:
    """Time that passes at once: nothing physical waits on it."""

    time_s: float = 0.0

    def now(self) -> float:
        return self.time_s

    def sleep(self, duration_s: float) -> None:
        self.time_s += max(duration_s, 0.0)


def dry_cell(cell: Cell, model: CellModel, safety: SafetyConfig) -> Cell:
    """The dry twin of an open cell: its camera and clock, and pretend arms and grippers
    starting from one reading of the real ones, each arm behind the safety layer."""
    arms: dict[ArmName, Arm] = {}
    grippers: dict[ArmName, Gripper] = {}
    for name in ("left", "right"):
        position = cell.arms[name].joint_state().position
        arms[name] = GuardedArm(DryArm(name, position, cell.clock), model, safety)
        real = cell.grippers[name]
        grippers[name] = DryGripper(cell.clock, real.holding(), real.opening_m())
    return Cell(
        arms,
        grippers,
        cell.camera,
        cell.clock,
        backend=f"dry run on {cell.backend}",
        display_cloth=cell.display_cloth,
    )


def recorded_cell(
    frame: DepthFrame,
    positions: dict[ArmName, FloatArray],
    holder: ArmName,
    model: CellModel,
    safety: SafetyConfig,
) -> Cell:
    """A dry cell around one recorded frame: the arms at ``positions``, ``holder``'s gripper
    holding the towel, no device anywhere."""
    clock = VirtualClock(frame.stamp_s)
    arms: dict[ArmName, Arm] = {
        name: GuardedArm(DryArm(name, positions[name].copy(), clock), model, safety)
        for name in ("left", "right")
    }
    grippers: dict[ArmName, Gripper] = {
        name: DryGripper(clock, name == holder) for name in ("left", "right")
    }
    return Cell(arms, grippers, RecordedCamera(frame, clock), clock, backend="recorded frame")
