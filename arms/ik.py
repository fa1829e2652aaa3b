"""Inverse kinematics for a pinch grasp, solved with placo.

A pinch grasp fixes where the TCP is and which way the gripper approaches;
the roll about the approach axis matters less (the fingers close across the
cloth either way), so it is free, or held near a preferred closing direction
within a tolerance. The other arm's joints are masked: it keeps its pose
exactly. A solution is returned only once it is within tolerance, inside the
joint limits and clear of collisions; otherwise an error carries the best
residual reached, so the caller never receives a bad configuration.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import placo
from unfold_towel.arms.collision import CollisionChecker
from unfold_towel.arms.errors import CollisionError, UnreachableError
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import ArmName
from unfold_towel.geometry import FloatArray, JointConfiguration, Vector3, angle_between

_MAX_STEP_RAD = 0.4
_SEED_METRES_PER_RADIAN = 0.2
"""How a seed's approach-direction error trades against its position error."""
_LIBRARY_SAMPLES = 12000
_POSTURE_WEIGHT = 1e-3
_POSTURE_RELEASE_M = 0.02
_STALL_ITERATIONS = 30


@dataclass(frozen=True)
class GraspPose:
    """Target for the TCP, in the cell's base frame.

    ``approach_in_base`` is the direction the gripper travels towards the grasp
    (the TCP's +z axis); ``closing_axis_in_base``, when given, is the preferred
    direction of finger closing (the TCP's +y axis, or its opposite, since the
    gripper is symmetric).
    """

    position_in_base: Vector3
    approach_in_base: Vector3
    closing_axis_in_base: Vector3 | None = None

    def __post_init__(self) -> None:
        position = np.asarray(self.position_in_base, dtype=np.float64).reshape(3)
        approach = np.asarray(self.approach_in_base, dtype=np.float64).reshape(3)
        if not (np.all(np.isfinite(position)) and np.all(np.isfinite(approach))):
            raise ValueError("grasp pose must be finite")
        norm = np.linalg.norm(approach)
        if norm < 1e-9:
            raise ValueError("approach direction must be nonzero")
        object.__setattr__(self, "position_in_base", position)
        object.__setattr__(self, "approach_in_base", approach / norm)
        if self.closing_axis_in_base is not None:
            closing = np.asarray(self.closing_axis_in_base, dtype=np.float64).reshape(3)
            closing = closing - approach / norm * float(closing @ approach / norm)
            if np.linalg.norm(closing) < 1e-9:
                raise ValueError("closing axis must not be parallel to the approach")
            object.__setattr__(self, "closing_axis_in_base", closing / np.linalg.norm(closing))

    @classmethod
    def from_tcp_pose(cls, tcp_in_base: npt.ArrayLike) -> GraspPose:
        pose = np.asarray(tcp_in_base, dtype=np.float64)
        return cls(pose[:3, 3], pose[:3, 2], pose[:3, 1])

    def offset(self, distance_m: float) -> GraspPose:
        """The same grasp moved ``distance_m`` back along its approach (positive = away)."""
        return GraspPose(
            self.position_in_base - self.approach_in_base * distance_m,
            self.approach_in_base,
            self.closing_axis_in_base,
        )


@dataclass(frozen=True)
class Residual:
    position_m: float
    approach_rad: float
    roll_rad: float


class GraspIK:
    """Placo kinematics solvers for each arm of one cell."""

    def __init__(self, cell: CellModel, checker: CollisionChecker) -> None:
        self._cell = cell
        self._checker = checker
        planning = cell.config.planning
        self._position_tolerance = planning.ik_position_tolerance_m
        self._angle_tolerance = planning.ik_angle_tolerance_rad
        self._roll_tolerance = planning.roll_tolerance_rad
        self._max_iterations = planning.ik_max_iterations
        self._restarts = planning.ik_restarts
        # Placo needs no visual meshes for kinematics; dropping them keeps loading fast.
        urdf = re.sub(r"<visual>.*?</visual>", "", cell.urdf, flags=re.S)
        self._robot = placo.RobotWrapper("", placo.Flags.ignore_collisions, urdf)
        for arm in cell.arms.values():
            for name, low, high in zip(arm.joint_names, arm.lower, arm.upper, strict=True):
                self._robot.set_joint_limits(name, float(low), float(high))
        self._offsets = {
            arm.name: np.array([self._robot.get_joint_offset(n) for n in arm.joint_names])
            for arm in cell.arms.values()
        }
        self._v_offsets = {
            arm.name: np.array([self._robot.get_joint_v_offset(n) for n in arm.joint_names])
            for arm in cell.arms.values()
        }
        self._solvers = {name: self._make_solver(name) for name in cell.arms}
        self._library = {name: _seed_library(cell, checker, name) for name in cell.arms}

    def _make_solver(self, arm: ArmName) -> _ArmSolver:
        solver = placo.KinematicsSolver(self._robot)
        solver.mask_fbase(True)
        solver.enable_joint_limits(True)
        for other, chain in self._cell.arms.items():
            if other != arm:
                for name in chain.joint_names:
                    solver.mask_dof(name)
        frame = self._cell.arms[arm].tcp_frame
        position = solver.add_position_task(frame, np.zeros(3))
        position.configure("position", "soft", 1.0)
        approach = solver.add_axisalign_task(frame, np.array([0.0, 0.0, 1.0]), np.eye(3)[2])
        approach.configure("approach", "soft", 1.0)
        closing = solver.add_axisalign_task(frame, np.array([0.0, 1.0, 0.0]), np.eye(3)[1])
        closing.configure("closing", "soft", 0.0)
        posture = solver.add_joints_task()
        posture.configure("posture", "soft", _POSTURE_WEIGHT)
        solver.add_regularization_task(1e-6)
        return _ArmSolver(solver, position, approach, closing, posture)

    def residual(self, q: JointConfiguration, arm: ArmName, target: GraspPose) -> Residual:
        tcp = self._cell.tcp_pose(q, arm)
        return _residual(tcp, target)

    def seeds(
        self,
        arm: ArmName,
        q_start: JointConfiguration,
        target: GraspPose,
        restarts: int | None = None,
        metres_per_joint_radian: float = 0.0,
    ) -> Iterator[FloatArray]:
        """Where descents start: ``q_start``'s arm, the arm's home and the library's
        configurations, those whose TCP lies nearest the target first, so the same
        inputs always give the same answer and most descents start on a
        collision-free branch a few steps from the goal. Lazy: a caller that
        succeeds early pays for no more seeds than it used.

        ``metres_per_joint_radian`` also ranks seeds by how far the joints must
        move from ``q_start``, for a caller that will then move the arm there:
        short moves sweep less, so they collide less and cost less to check.
        """
        chain = self._cell.arms[arm]
        count = self._restarts if restarts is None else restarts
        library = self._library[arm]
        q_start = np.asarray(q_start, dtype=np.float64)
        own = [q_start[chain.q_indices], chain.home]
        tcps = [self._cell.tcp_pose(self._cell.with_arm(q_start, arm, q), arm) for q in own]
        configurations = np.vstack([own, library.configurations])
        positions = np.vstack([[t[:3, 3] for t in tcps], library.positions])
        approaches = np.vstack([[t[:3, 2] for t in tcps], library.approaches])
        distance = (
            np.linalg.norm(positions - target.position_in_base, axis=1)
            + _SEED_METRES_PER_RADIAN
            * np.arccos(np.clip(approaches @ target.approach_in_base, -1.0, 1.0))
            + metres_per_joint_radian
            * np.abs(configurations - q_start[chain.q_indices]).sum(axis=1)
        )
        # Nearest first, skipping configurations that would collide where the other arm is now.
        given = 0
        for index in np.argsort(distance, kind="stable"):
            if given == count + len(own):
                return
            q_seed = self._cell.with_arm(q_start, arm, configurations[index])
            if self._checker.is_clear(q_seed):
                given += 1
                yield configurations[index]

    def solve(
        self,
        arm: ArmName,
        target: GraspPose,
        q_start: JointConfiguration,
        *,
        restarts: int | None = None,
    ) -> JointConfiguration:
        """A collision-free configuration with the TCP on ``target``; the other arm unchanged.

        Raises :class:`CollisionError` when every converged solution collides,
        :class:`UnreachableError` with the best residual when none converged.
        """
        return self.solve_from_seeds(
            arm, target, q_start, self.seeds(arm, q_start, target, restarts)
        )

    def solve_from_seeds(
        self,
        arm: ArmName,
        target: GraspPose,
        q_start: JointConfiguration,
        seeds: Iterable[FloatArray],
    ) -> JointConfiguration:
        chain = self._cell.arms[arm]
        q_start = np.asarray(q_start, dtype=np.float64)
        best: Residual | None = None
        contact = None
        for seed in seeds:
            q_arm, residual = self._descend(arm, target, q_start, seed)
            if best is None or _score(residual) < _score(best):
                best = residual
            if not self._converged(residual) or not chain.within_limits(q_arm):
                continue
            q = self._cell.with_arm(q_start, arm, q_arm)
            found = self._checker.first_contact(q)
            if found is None:
                return q
            contact = contact or found
        what = f"{arm} grasp at {np.round(target.position_in_base, 3)}"
        if contact is not None:
            raise CollisionError(what, contact.first, contact.second)
        assert best is not None
        raise UnreachableError(what, best.position_m, best.approach_rad)

    def _converged(self, residual: Residual) -> bool:
        return (
            residual.position_m <= self._position_tolerance
            and residual.approach_rad <= self._angle_tolerance
            and residual.roll_rad <= self._roll_tolerance + 1e-9
        )

    def _descend(
        self, arm: ArmName, target: GraspPose, q_cell: FloatArray, seed: FloatArray
    ) -> tuple[FloatArray, Residual]:
        chain = self._cell.arms[arm]
        parts = self._solvers[arm]
        state_q = self._robot.state.q
        for other in self._cell.arms.values():
            state_q[self._offsets[other.name]] = q_cell[other.q_indices]
        state_q[self._offsets[arm]] = np.clip(seed, chain.lower, chain.upper)
        self._robot.state.q = state_q
        parts.position.target_world = target.position_in_base
        parts.approach.targetAxis_world = target.approach_in_base
        prefer_roll = target.closing_axis_in_base is not None
        if prefer_roll:
            closing = np.asarray(target.closing_axis_in_base)
            parts.closing.targetAxis_world = closing
        parts.closing.configure("closing", "soft", 0.05 if prefer_roll else 0.0)
        # A weak pull towards the seed keeps the seed's arm shape (elbow, wrist), which
        # was collision-free, instead of folding into whatever reaches the target.
        # Near the target it is released, so it cannot bias the converged solution.
        parts.posture.set_joints(
            {name: float(value) for name, value in zip(chain.joint_names, seed, strict=True)}
        )
        parts.posture.configure("posture", "soft", _POSTURE_WEIGHT)
        posture_on = True
        residual = Residual(np.inf, np.inf, np.inf)
        best_score, best_iteration = np.inf, 0
        for iteration in range(self._max_iterations):
            self._robot.update_kinematics()
            tcp = self._robot.get_T_world_frame(chain.tcp_frame)
            residual = _residual(tcp, target)
            if self._converged(residual) and residual.position_m < self._position_tolerance / 4:
                break
            if posture_on and residual.position_m < _POSTURE_RELEASE_M:
                parts.posture.configure("posture", "soft", 0.0)
                posture_on = False
            score = _score(residual)
            if score < 0.99 * best_score:
                best_score, best_iteration = score, iteration
            elif iteration - best_iteration > _STALL_ITERATIONS:
                break  # stuck in a local minimum or at a limit: let the next seed try
            if prefer_roll:
                # The gripper is symmetric: aim the closing axis at whichever sign is nearer.
                if float(tcp[:3, 1] @ closing) < 0:
                    parts.closing.targetAxis_world = -closing
                else:
                    parts.closing.targetAxis_world = closing
            # Full Newton steps overshoot into joint limits on large reorientations and
            # stall there; a bounded step keeps the descent in the basin it started in.
            try:
                step = parts.solver.solve(False)[self._v_offsets[arm]]
            except RuntimeError:
                break  # placo's QP found no finite step (a degenerate pose): the next seed
            largest = float(np.max(np.abs(step)))
            if largest > _MAX_STEP_RAD:
                step *= _MAX_STEP_RAD / largest
            state_q = self._robot.state.q
            state_q[self._offsets[arm]] += step
            self._robot.state.q = state_q
        q_arm = np.array(self._robot.state.q[self._offsets[arm]])
        return q_arm, residual


@dataclass
class _ArmSolver:
    solver: placo.KinematicsSolver
    position: placo.PositionTask
    approach: placo.AxisAlignTask
    closing: placo.AxisAlignTask
    posture: placo.JointsTask


def _residual(tcp_in_base: FloatArray, target: GraspPose) -> Residual:
    position = float(np.linalg.norm(tcp_in_base[:3, 3] - target.position_in_base))
    approach = angle_between(tcp_in_base[:3, 2], target.approach_in_base)
    roll = 0.0
    if target.closing_axis_in_base is not None:
        closing = tcp_in_base[:3, 1]
        roll = min(
            angle_between(closing, target.closing_axis_in_base),
            angle_between(-closing, target.closing_axis_in_base),
        )
    return Residual(position, approach, roll)


def _score(residual: Residual) -> float:
    return residual.position_m + 0.1 * residual.approach_rad


@dataclass(frozen=True)
class _SeedLibrary:
    """Collision-free configurations of one arm (other arm at home) and their TCP poses."""

    configurations: FloatArray
    positions: FloatArray
    approaches: FloatArray


def _seed_library(cell: CellModel, checker: CollisionChecker, arm: ArmName) -> _SeedLibrary:
    chain = cell.arms[arm]
    rng = np.random.default_rng(0)
    home = cell.home()
    kept, positions, approaches = [], [], []
    for _ in range(_LIBRARY_SAMPLES):
        q_arm = rng.uniform(chain.lower, chain.upper)
        q = cell.with_arm(home, arm, q_arm)
        if not checker.is_clear(q):
            continue
        tcp = cell.tcp_pose(q, arm)
        kept.append(q_arm)
        positions.append(tcp[:3, 3])
        approaches.append(tcp[:3, 2])
    return _SeedLibrary(np.array(kept), np.array(positions), np.array(approaches))
