"""A grasp plan: approach, pre-grasp, grasp and retreat, checked end to end.

The plan is returned only whole: IK for every waypoint, a jerk-limited
trajectory joining them, and a collision check of the swept path. Any failure
is an error, so a caller holding a plan holds something safe to execute.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from unfold_towel.arms.collision import CollisionChecker
from unfold_towel.arms.errors import CollisionError, PlanningError
from unfold_towel.arms.ik import GraspIK, GraspPose
from unfold_towel.arms.model import CellModel
from unfold_towel.arms.trajectory import ArmTrajectory, Segment, plan_segment
from unfold_towel.configs.cell import ArmName

from unfold_towel.geometry import FloatArray, JointConfiguration


@dataclass(frozen=True)
class Waypoint:
    label: str
    pose: GraspPose
    q: JointConfiguration
    """Whole-cell configuration at the waypoint."""


@dataclass(frozen=True)
class GraspPlan:
    arm: ArmName
    waypoints: tuple[Waypoint, ...]
    trajectory: ArmTrajectory
    checked_samples: int
    stage_ms: dict[str, float] = field(default_factory=dict)

    def waypoint(self, label: str) -> Waypoint:
        return next(w for w in self.waypoints if w.label == label)


class GraspPlanner:
    def __init__(self, cell: CellModel) -> None:
        self.cell = cell
        self.checker = CollisionChecker(cell)
        self.ik = GraspIK(cell, self.checker)
        self._reach = {name: _joint_reach(cell, name) for name in cell.arms}

    def plan(self, arm: ArmName, target: GraspPose, q_start: JointConfiguration) -> GraspPlan:
        """From ``q_start`` (whole cell, the other arm held still) to a grasp at ``target``.

        Each IK seed gives one candidate plan: the approach is solved from the
        seed and every later waypoint continues from the one before, so the arm
        keeps one branch through the grasp. The first candidate whose waypoints,
        trajectory and swept path all pass is returned; otherwise the error of
        the candidate that got furthest is raised.
        """
        planning = self.cell.config.planning
        q_start = np.asarray(q_start, dtype=np.float64)
        contact = self.checker.first_contact(q_start)
        if contact is not None:
            raise CollisionError("start configuration", contact.first, contact.second)
        poses = (
            ("approach", target.offset(planning.approach_distance_m)),
            ("pregrasp", target.offset(planning.pregrasp_distance_m)),
            ("grasp", target),
            ("retreat", target.offset(planning.retreat_distance_m)),
        )
        stage_ms = {"ik": 0.0, "trajectory": 0.0, "collision": 0.0}
        failures: list[tuple[int, PlanningError]] = []
        for seed in self.ik.seeds(arm, q_start):
            try:
                return self._candidate(arm, q_start, seed, poses, stage_ms)
            except _CandidateFailedError as failed:
                failures.append((failed.stage, failed.error))
        raise max(failures, key=lambda failure: failure[0])[1]

    def _candidate(
        self,
        arm: ArmName,
        q_start: FloatArray,
        seed: FloatArray,
        poses: tuple[tuple[str, GraspPose], ...],
        stage_ms: dict[str, float],
    ) -> GraspPlan:
        planning = self.cell.config.planning
        chain = self.cell.arms[arm]
        started = time.perf_counter()
        waypoints: list[Waypoint] = []
        q = q_start
        for stage, (label, pose) in enumerate(poses):
            try:
                q = self.ik.solve_from_seeds(
                    arm, pose, q, [seed if stage == 0 else q[chain.q_indices]]
                )
            except PlanningError as error:
                stage_ms["ik"] += (time.perf_counter() - started) * 1e3
                raise _CandidateFailedError(stage, error) from error
            waypoints.append(Waypoint(label, pose, q))
        stage_ms["ik"] += (time.perf_counter() - started) * 1e3
        started = time.perf_counter()
        segments: list[Segment] = []
        previous = q_start[chain.q_indices]
        for waypoint in waypoints:
            scale = 1.0 if waypoint.label == "approach" else planning.grasp_speed_scale
            goal = waypoint.q[chain.q_indices]
            segments.append(plan_segment(chain, f"to {waypoint.label}", previous, goal, scale))
            previous = goal
        trajectory = ArmTrajectory(arm, chain.joint_names, tuple(segments))
        stage_ms["trajectory"] += (time.perf_counter() - started) * 1e3
        started = time.perf_counter()
        try:
            checked = self._check_path(arm, q_start, trajectory)
        except CollisionError as error:
            raise _CandidateFailedError(len(poses), error) from error
        finally:
            stage_ms["collision"] += (time.perf_counter() - started) * 1e3
        return GraspPlan(arm, tuple(waypoints), trajectory, checked, dict(stage_ms))

    def _check_path(self, arm: ArmName, q_cell: FloatArray, trajectory: ArmTrajectory) -> int:
        """Check the joint-space line of each segment at samples close enough that no point
        of the arm travels more than ``collision_step_m`` from one to the next.

        Against a still obstacle (table, other arm), a pair that keeps its
        clearance at every sample therefore keeps at least its clearance less
        half a step in between.
        """
        chain = self.cell.arms[arm]
        step_m = self.cell.config.planning.collision_step_m
        reach = self._reach[arm]
        checked = 0
        elapsed = 0.0
        for segment in trajectory.segments:
            delta = segment.goal - segment.start
            count = max(1, math.ceil(float(np.abs(delta) @ reach) / step_m))
            for s in np.linspace(0.0, 1.0, count + 1)[1:]:
                q = q_cell.copy()
                q[chain.q_indices] = segment.start + s * delta
                checked += 1
                if not self.checker.is_clear(q):
                    contact = self.checker.first_contact(q)
                    raise CollisionError(
                        f"{arm} trajectory {segment.label}",
                        contact.first if contact else "?",
                        contact.second if contact else "?",
                        elapsed + _time_at_fraction(segment, s),
                    )
            elapsed += segment.duration_s
        return checked


class _CandidateFailedError(Exception):
    def __init__(self, stage: int, error: PlanningError) -> None:
        super().__init__(str(error))
        self.stage = stage
        self.error = error


def _time_at_fraction(segment: Segment, fraction: float) -> float:
    """When a phase-synchronised segment has covered ``fraction`` of its joint-space line."""
    moving = int(np.argmax(np.abs(segment.goal - segment.start)))
    target = segment.start[moving] + fraction * (segment.goal[moving] - segment.start[moving])
    found = segment.trajectory.get_first_time_at_position(moving, float(target))
    return float(found) if found is not None else segment.duration_s * fraction


def _joint_reach(cell: CellModel, arm: ArmName) -> FloatArray:
    """For each joint of the arm, a bound on how far any collision envelope it moves lies
    from its origin: rotating it by ``dq`` moves no such point more than ``reach * |dq|``.
    """
    model = cell.model
    chain = cell.arms[arm]
    joint_ids = [model.getJointId(name) for name in chain.joint_names]
    reach = np.zeros(len(joint_ids))
    for obj in cell.collision_model.geometryObjects:
        if obj.parentJoint not in chain.pin_joint_ids:
            continue
        geometry = obj.geometry
        extent = (
            float(np.linalg.norm(obj.placement.translation))
            + float(getattr(geometry, "halfLength", 0.0))
            + float(getattr(geometry, "radius", 0.0))
            + float(np.linalg.norm(getattr(geometry, "halfSide", np.zeros(3))))
        )
        position = joint_ids.index(obj.parentJoint)
        # Walk from the geometry's joint back towards the base, adding link offsets.
        for index in range(position, -1, -1):
            reach[index] = max(reach[index], extent)
            extent += float(np.linalg.norm(model.jointPlacements[joint_ids[index]].translation))
    return reach
