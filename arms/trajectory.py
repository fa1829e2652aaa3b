"""Jerk-limited joint trajectories through rest-to-rest waypoints, computed by ruckig.

Each segment starts and ends at rest, so the arm stops at every waypoint
(pre-grasp, grasp) as a grasp needs. Ruckig's phase synchronisation makes the
joints move in proportion, so each segment is the straight line between its
waypoints in joint space: collision checks sample that line, whatever the
timing, and the timing is the fastest the velocity, acceleration and jerk
limits allow.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory
from unfold_towel.arms.errors import LimitError, PlanningError
from unfold_towel.arms.model import ArmChain
from unfold_towel.geometry import FloatArray


@dataclass(frozen=True)
class Segment:
    """One rest-to-rest move of one arm."""

    label: str
    start: FloatArray
    goal: FloatArray
    trajectory: Trajectory
    speed_scale: float

    @property
    def duration_s(self) -> float:
        return float(self.trajectory.duration)


@dataclass(frozen=True)
class ArmTrajectory:
    """Consecutive segments of one arm, in the arm's joint order."""

    arm: str
    joint_names: tuple[str, ...]
    segments: tuple[Segment, ...]

    @property
    def duration_s(self) -> float:
        return sum(segment.duration_s for segment in self.segments)

    @property
    def start(self) -> FloatArray:
        return self.segments[0].start

    @property
    def goal(self) -> FloatArray:
        return self.segments[-1].goal

    def at_time(self, time_s: float) -> tuple[FloatArray, FloatArray]:
        """Position and velocity ``time_s`` after the start (held at the goal afterwards)."""
        for segment in self.segments:
            if time_s <= segment.duration_s:
                p, v, _ = segment.trajectory.at_time(max(time_s, 0.0))
                return np.asarray(p), np.asarray(v)
            time_s -= segment.duration_s
        return self.goal.copy(), np.zeros_like(self.goal)

    def split(self, count: int) -> tuple[ArmTrajectory, ArmTrajectory]:
        """The first ``count`` segments and the rest, as two trajectories."""
        if not 0 < count < len(self.segments):
            raise ValueError(f"cannot split {len(self.segments)} segments after {count}")
        return (
            ArmTrajectory(self.arm, self.joint_names, self.segments[:count]),
            ArmTrajectory(self.arm, self.joint_names, self.segments[count:]),
        )

    def sample(self, rate_hz: float) -> SampledTrajectory:
        """Positions, velocities and accelerations at ``rate_hz``, ends included."""
        times, q, qd, qdd, labels = [], [], [], [], []
        offset = 0.0
        for index, segment in enumerate(self.segments):
            duration = segment.duration_s
            local = np.arange(0.0, duration, 1.0 / rate_hz)
            if index == len(self.segments) - 1:
                local = np.append(local, duration)
            for t in local:
                p, v, a = segment.trajectory.at_time(float(t))
                times.append(offset + t)
                q.append(p)
                qd.append(v)
                qdd.append(a)
                labels.append(index)
            offset += duration
        return SampledTrajectory(
            np.array(times),
            np.array(q),
            np.array(qd),
            np.array(qdd),
            np.array(labels, dtype=np.int64),
        )


@dataclass(frozen=True)
class SampledTrajectory:
    """(n,) times in s and (n, dof) joint states; ``segment`` says which segment each is in."""

    time_s: FloatArray
    position: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    segment: npt.NDArray[np.int64]


def plan_segment(
    chain: ArmChain, label: str, start: npt.ArrayLike, goal: npt.ArrayLike, speed_scale: float = 1.0
) -> Segment:
    """A time-optimal, jerk-limited rest-to-rest move within ``chain``'s limits.

    ``speed_scale`` in (0, 1] scales velocity, acceleration and jerk limits
    together, for the slow last centimetres of a grasp.
    """
    start_q = np.asarray(start, dtype=np.float64)
    goal_q = np.asarray(goal, dtype=np.float64)
    for name, values in (("start", start_q), ("goal", goal_q)):
        if not chain.within_limits(values):
            raise LimitError(
                f"{chain.name} {label}: {name} configuration is outside the joint limits"
            )
    if not 0.0 < speed_scale <= 1.0:
        raise ValueError(f"speed_scale must lie in (0, 1], got {speed_scale}")
    dof = chain.dof
    otg = Ruckig(dof)
    inp = InputParameter(dof)
    inp.current_position = start_q.tolist()
    inp.current_velocity = [0.0] * dof
    inp.current_acceleration = [0.0] * dof
    inp.target_position = goal_q.tolist()
    inp.target_velocity = [0.0] * dof
    inp.target_acceleration = [0.0] * dof
    inp.max_velocity = (chain.max_velocity * speed_scale).tolist()
    inp.max_acceleration = (chain.max_acceleration * speed_scale).tolist()
    inp.max_jerk = (chain.max_jerk * speed_scale).tolist()
    inp.synchronization = Synchronization.Phase
    inp.min_position = chain.lower.tolist()
    inp.max_position = chain.upper.tolist()
    trajectory = Trajectory(dof)
    result = otg.calculate(inp, trajectory)
    if result not in (Result.Working, Result.Finished):
        raise PlanningError(f"{chain.name} {label}: ruckig could not plan the move ({result})")
    lowest = np.array([extremum.min for extremum in trajectory.position_extrema])
    highest = np.array([extremum.max for extremum in trajectory.position_extrema])
    if np.any(lowest < chain.lower - 1e-9) or np.any(highest > chain.upper + 1e-9):
        raise LimitError(f"{chain.name} {label}: the move would leave the position limits")
    return Segment(label, start_q, goal_q, trajectory, speed_scale)
