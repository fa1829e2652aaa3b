"""A grasp plan: approach, pre-grasp, grasp and retreat, checked end to end.

The plan is returned only whole: IK for every waypoint, a jerk-limited
trajectory joining them, and a collision check of the swept path. Any failure
is an error, so a caller holding a plan holds something safe to execute.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from unfold_towel.arms.collision import CollisionChecker
from unfold_towel.arms.errors import CollisionError, PlanningError, WorkspaceError
from unfold_towel.arms.ik import GraspIK, GraspPose
from unfold_towel.arms.model import CellModel
from unfold_towel.arms.trajectory import ArmTrajectory, Segment, plan_segment
from unfold_towel.arms.workspace import first_outside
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
    stage_ms: dict[str, float] = field(default_factory=dict)

    def waypoint(self, label: str) -> Waypoint:
        return next(w for w in self.waypoints if w.label == label)


class GraspPlanner:
    def __init__(self, cell: CellModel) -> None:
        self.cell = cell
        self.checker = CollisionChecker(cell)
        self.ik = GraspIK(cell, self.checker)

    def holding_configuration(self) -> tuple[ArmName, JointConfiguration]:
        """The free arm's name, and the cell with gripper A at its hold pose and the free
        arm at home: where every unfolding step starts. Like a plan, it prefers the
        solution nearest home in joint space, the one the arm reaches with least sweep.
        """
        hold = self.cell.config.hold
        target = GraspPose.from_tcp_pose(hold.tcp_in_base.matrix)
        home = self.cell.home()
        seeds = self.ik.seeds(
            hold.arm, home, target, metres_per_joint_radian=_METRES_PER_JOINT_RADIAN
        )
        q = self.ik.solve_from_seeds(hold.arm, target, home, seeds)
        free: ArmName = "right" if hold.arm == "left" else "left"
        return free, q

    def plan(
        self,
        arm: ArmName,
        target: GraspPose,
        q_start: JointConfiguration,
        seeds: Iterable[FloatArray] | None = None,
    ) -> GraspPlan:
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
        if seeds is None:
            seeds = self.ik.seeds(
                arm, q_start, target, metres_per_joint_radian=_METRES_PER_JOINT_RADIAN
            )
        for seed in seeds:
            try:
                return self._candidate(arm, q_start, seed, poses, stage_ms)
            except _CandidateFailedError as failed:
                failures.append((failed.stage, failed.error))
        raise max(failures, key=lambda failure: failure[0])[1]

    def plan_move(
        self,
        arm: ArmName,
        q_goal_arm: FloatArray,
        q_start: JointConfiguration,
        label: str,
        speed_scale: float = 1.0,
    ) -> ArmTrajectory:
        """One collision-checked, jerk-limited move of ``arm`` to a joint configuration."""
        chain = self.cell.arms[arm]
        q_start = np.asarray(q_start, dtype=np.float64)
        segment = plan_segment(chain, label, q_start[chain.q_indices], q_goal_arm, speed_scale)
        trajectory = ArmTrajectory(arm, chain.joint_names, (segment,))
        self._check_path(arm, q_start, trajectory)
        return trajectory

    def plan_home(
        self, arm: ArmName, q_start: JointConfiguration, came_by: Sequence[FloatArray] = ()
    ) -> ArmTrajectory:
        """``arm`` back to its home configuration: straight there, or, when that joint path
        sweeps through the other arm (a free gripper letting go right beside the holder's),
        first backing the TCP away along one of :data:`BACK_OFF_M` and home from there, or,
        when those collide too (an arm low beside the stand), back the way it came.

        ``came_by`` holds the arm's configurations at the start of each segment it has
        moved along since it was last home, oldest first. Every segment is a straight line
        in joint space, checked clear when it was planned, and run backwards it sweeps the
        same line; the retrace is checked again all the same, since the other arm may have
        moved since."""
        chain = self.cell.arms[arm]
        q_start = np.asarray(q_start, dtype=np.float64)
        try:
            return self.plan_move(arm, chain.home, q_start, "to home")
        except CollisionError as error:
            failure: PlanningError = error
        tcp = self.cell.tcp_pose(q_start, arm)
        other: ArmName = "right" if arm == "left" else "left"
        away = tcp[:3, 3] - self.cell.tcp_pose(q_start, other)[:3, 3]
        away[2] = 0.0
        away /= max(float(np.linalg.norm(away)), 1e-9)
        for direction in (away, np.array([0.0, 0.0, -1.0]), -tcp[:3, 2]):
            for distance in BACK_OFF_M:
                target = GraspPose(tcp[:3, 3] + distance * direction, tcp[:3, 2], tcp[:3, 1])
                try:
                    back = self.plan_to_pose(arm, target, q_start, "back off")
                    q_back = self.cell.with_arm(q_start, arm, back.segments[-1].goal)
                    home = self.plan_move(arm, chain.home, q_back, "to home")
                except PlanningError as error:
                    failure = error
                    continue
                return ArmTrajectory(arm, chain.joint_names, back.segments + home.segments)
        if came_by:
            try:
                return self._retrace(arm, q_start, [*reversed(came_by), chain.home])
            except PlanningError as error:
                failure = error
        raise failure

    def _retrace(
        self, arm: ArmName, q_start: FloatArray, waypoints: Sequence[FloatArray]
    ) -> ArmTrajectory:
        """Through ``waypoints``, each leg checked the way it was first travelled: the
        swept-line check lets a path graze its clearance by half a step between the
        configurations it samples, and run from the other end it samples others."""
        chain = self.cell.arms[arm]
        segments: list[Segment] = []
        as_travelled: list[Segment] = []
        previous = q_start[chain.q_indices]
        for goal in waypoints:
            if np.allclose(goal, previous, atol=1e-6):
                continue
            segments.append(plan_segment(chain, "retrace", previous, goal))
            as_travelled.insert(0, plan_segment(chain, "retrace", goal, previous))
            previous = np.asarray(goal, dtype=np.float64)
        if not segments:
            raise PlanningError(f"{arm} arm: no way back to retrace")
        self._check_path(arm, q_start, ArmTrajectory(arm, chain.joint_names, tuple(as_travelled)))
        return ArmTrajectory(arm, chain.joint_names, tuple(segments))

    def plan_to_pose(
        self,
        arm: ArmName,
        target: GraspPose,
        q_start: JointConfiguration,
        label: str,
        speed_scale: float = 1.0,
    ) -> ArmTrajectory:
        """A move that puts ``arm``'s TCP on ``target``, on the IK branch nearest the start."""
        q_start = np.asarray(q_start, dtype=np.float64)
        chain = self.cell.arms[arm]
        failure: PlanningError | None = None
        for seed in self.ik.seeds(
            arm, q_start, target, metres_per_joint_radian=_METRES_PER_JOINT_RADIAN
        ):
            try:
                q_goal = self.ik.solve_from_seeds(arm, target, q_start, [seed])
                return self.plan_move(arm, q_goal[chain.q_indices], q_start, label, speed_scale)
            except PlanningError as error:
                # A path that collides is a worse failure than a pose out of reach.
                if failure is None or isinstance(error, CollisionError | WorkspaceError):
                    failure = error
        assert failure is not None
        raise failure

    def plan_to_pose_via_home(
        self,
        arm: ArmName,
        target: GraspPose,
        q_start: JointConfiguration,
        label: str,
        came_by: Sequence[FloatArray] = (),
    ) -> ArmTrajectory:
        """To ``target`` through the arm's home configuration, for when the straight joint
        path from a low, reaching pose sweeps through the table or the arm itself; home by
        :meth:`plan_home`, so by the way it came (``came_by``) when nothing else is clear."""
        chain = self.cell.arms[arm]
        to_home = self.plan_home(arm, q_start, came_by)
        q_home = self.cell.with_arm(np.asarray(q_start, dtype=np.float64), arm, chain.home)
        onward = self.plan_to_pose(arm, target, q_home, label)
        return ArmTrajectory(arm, chain.joint_names, to_home.segments + onward.segments)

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
        # The grasp is the most cluttered waypoint (deepest in, nearest the towel and the
        # other arm), so it picks the branch; the others continue outward from it.
        by_label = dict(poses)
        solved: dict[str, FloatArray] = {}
        for stage, (label, seeded_by) in enumerate(_SOLVE_ORDER):
            q_seed = q_start if seeded_by is None else solved[seeded_by]
            seed_arm = seed if seeded_by is None else q_seed[chain.q_indices]
            try:
                solved[label] = self.ik.solve_from_seeds(arm, by_label[label], q_seed, [seed_arm])
            except PlanningError as error:
                stage_ms["ik"] += (time.perf_counter() - started) * 1e3
                raise _CandidateFailedError(stage, error) from error
        waypoints = [Waypoint(label, pose, solved[label]) for label, pose in poses]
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
            self._check_path(arm, q_start, trajectory)
        except (CollisionError, WorkspaceError) as error:
            raise _CandidateFailedError(len(poses), error) from error
        finally:
            stage_ms["collision"] += (time.perf_counter() - started) * 1e3
        return GraspPlan(arm, tuple(waypoints), trajectory, dict(stage_ms))

    def _check_path(self, arm: ArmName, q_cell: FloatArray, trajectory: ArmTrajectory) -> None:
        """Every segment's swept joint-space line, as the collision checker bounds it, and
        the TCP inside the workspace box, sampled as the safety layer will check it."""
        step_m = self.cell.config.planning.collision_step_m
        elapsed = 0.0
        for segment in trajectory.segments:
            fraction = self.checker.first_break_on_line(
                arm, q_cell, segment.start, segment.goal, step_m
            )
            if fraction is not None:
                q = self.cell.with_arm(
                    q_cell, arm, segment.start + fraction * (segment.goal - segment.start)
                )
                contact = self.checker.first_contact(q)
                raise CollisionError(
                    f"{arm} trajectory {segment.label}",
                    contact.first if contact else "?",
                    contact.second if contact else "?",
                    elapsed + _time_at_fraction(segment, fraction),
                )
            elapsed += segment.duration_s
        samples = trajectory.sample(WORKSPACE_RATE_HZ)
        outside = first_outside(self.cell, arm, samples.position, self.cell.config.safety.workspace)
        if outside is not None:
            raise WorkspaceError(
                f"{arm} trajectory leaves the workspace at t = {samples.time_s[outside[0]]:.2f} s "
                f"(TCP at {np.round(outside[1], 3).tolist()} m)"
            )


WORKSPACE_RATE_HZ = 100.0
BACK_OFF_M = (0.1, 0.2)
"""How far an arm backs its TCP away before going home, when straight home collides."""
_METRES_PER_JOINT_RADIAN = 0.03
"""How much a seed's joint distance from the start counts against its TCP distance."""

_SOLVE_ORDER: tuple[tuple[str, str | None], ...] = (
    ("grasp", None),
    ("pregrasp", "grasp"),
    ("approach", "pregrasp"),
    ("retreat", "grasp"),
)
"""Each waypoint and the one whose solution seeds it (None: the candidate's seed)."""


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
