"""The hardware interface: one protocol per role, the same for every backend.

Everything above robots/ talks to a :class:`Cell` and never learns which backend
runs. Commands that take time return a :class:`Motion` the caller polls, so the
task's state machine never blocks; time itself comes from the cell's
:class:`Clock`, which a real cell reads off the wall and the simulation
advances by stepping its physics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Protocol

from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.configs.cell import ArmName
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray, IntArray


class MotionStatus(Enum):
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    CANCELLED = "cancelled"
    FAULTED = "faulted"


class Motion(Protocol):
    """Something a device is doing: a trajectory, a gripper opening or closing."""

    @property
    def status(self) -> MotionStatus: ...

    @property
    def message(self) -> str:
        """Why it faulted or was cancelled; empty otherwise."""
        ...

    def wait(self, timeout_s: float) -> MotionStatus:
        """Block until the motion ends or ``timeout_s`` passes; the status then. For
        scripts and bring-up: the task polls ``status`` instead, so it never blocks."""
        ...

    def cancel(self) -> None:
        """Stop the motion: an arm comes to rest within its limits, a gripper stays put."""
        ...


@dataclass(frozen=True)
class JointState:
    """Measured joint positions (rad) and velocities (rad/s) in the arm's joint order."""

    position: FloatArray
    velocity: FloatArray
    stamp_s: float


@dataclass(frozen=True)
class Wrench:
    """What the wrist's force/torque sensor feels from the load in the gripper, at the
    TCP, in the base frame: a hanging towel reads ``(0, 0, -m g)``. A real sensor drifts,
    so a decision compares two readings (one taken with nothing held, the tare), never
    one reading with zero."""

    force_n: FloatArray
    torque_nm: FloatArray
    stamp_s: float


class Arm(Protocol):
    name: ArmName

    def joint_state(self) -> JointState: ...

    def wrench(self) -> Wrench:
        """The wrist force/torque sensor's present reading."""
        ...

    def execute(self, trajectory: ArmTrajectory) -> Motion:
        """Start following ``trajectory`` from the present state; returns at once."""
        ...

    def stop(self) -> None:
        """Come to rest as fast as the limits allow and command nothing more."""
        ...


class Gripper(Protocol):
    def open(self) -> Motion: ...

    def close(self) -> Motion: ...

    def holding(self) -> bool:
        """The gripper's own object detection: closed on something, not on nothing."""
        ...

    def opening_m(self) -> float:
        """The gap between the fingers (m) as the gripper measures it. Closed on cloth, the
        cloth's squeezed thickness: one layer reads thinner than a corner caught with a
        second sheet (``GripperConfig.one_layer_gap_m``)."""
        ...


class DepthCamera(Protocol):
    def capture(self, timeout_s: float) -> DepthFrame:
        """One frame with its intrinsics, pose and stamp; raises HardwareError on timeout."""
        ...


class Clock(Protocol):
    def now(self) -> float: ...

    def sleep(self, duration_s: float) -> None:
        """Let ``duration_s`` pass: the wall on a real cell, the physics in simulation."""
        ...


@dataclass
class Cell:
    """The two arms, their grippers and the camera, each behind its protocol.

    ``arms`` are the guarded arms (:mod:`unfold_towel.robots.safety`): every
    trajectory passes the safety layer before a backend sees it.
    """

    arms: dict[ArmName, Arm]
    grippers: dict[ArmName, Gripper]
    camera: DepthCamera
    clock: Clock
    backend: str
    display_cloth: Callable[[], tuple[FloatArray, IntArray]] | None = None
    """The simulated cloth's vertices (base frame) and triangles, for previews to draw and
    nothing else: no decision may read it, and a real cell has none."""

    def stop(self) -> None:
        """The safe state: both arms stopped, grippers left as they are (holding what they
        hold), nothing more commanded."""
        for arm in self.arms.values():
            arm.stop()
