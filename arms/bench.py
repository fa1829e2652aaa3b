"""Grasp-planning benchmark: random reachable grasps in front of the camera.

A target counts as reachable when an exhaustive search (many more IK seeds
than the planner uses) finds collision-free configurations for all four of its
waypoints; the planner, with its normal settings, is then scored on those.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np
from unfold_towel.arms.errors import PlanningError
from unfold_towel.arms.grasp_plan import GraspPlan, GraspPlanner
from unfold_towel.arms.ik import GraspPose
from unfold_towel.arms.model import ArmChain, CellModel
from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.configs.cell import ArmName
from unfold_towel.geometry import FloatArray, JointConfiguration, invert_pose, transform_points

_ORACLE_RESTARTS = 64
_NUMERICAL_TOLERANCE = 1e-6


@dataclass(frozen=True)
class ArmsBenchResult:
    targets: int
    ik_success_rate: float
    median_plan_ms: float
    p95_plan_ms: float
    max_limit_violation: float
    collisions: int
    rejected_unreachable: int
    baseline: dict[str, float]
    """The same targets planned from 16 uniform random IK seeds, the classic restart
    scheme, instead of the seed library: success rate and median time."""

    def as_dict(self) -> dict[str, object]:
        return dict(self.__dict__)


def sample_grasp_target(cell: CellModel, rng: np.random.Generator) -> GraspPose:
    """A pinch grasp on a towel hanging in view: a point the camera sees, within 0.3 m
    sideways of the hold point and between 5 and 80 cm below it, approached from the
    robot's side within 50 degrees of the camera's viewing axis reversed, fingers
    closing in any direction.
    """
    config = cell.config
    camera_in_base = config.camera.pose_in_base.matrix
    intrinsics = config.camera.camera_info.intrinsics
    hold = np.asarray(config.hold.tcp_in_base.xyz)
    towards_camera = camera_in_base[:3, 3] - hold
    towards_camera[2] = 0.0
    towards_camera /= np.linalg.norm(towards_camera)
    while True:
        point = hold + np.array(
            [rng.uniform(-0.05, 0.1), rng.uniform(-0.3, 0.3), rng.uniform(-0.8, -0.05)]
        )
        in_camera = transform_points(invert_pose(camera_in_base), point)[0]
        if in_camera[2] <= 0:
            continue
        u, v = intrinsics.project(in_camera)[0]
        if 0 <= u < intrinsics.width_in_pixels and 0 <= v < intrinsics.height_in_pixels:
            break
    while True:
        approach = towards_camera + rng.normal(0.0, 0.6, 3)
        approach /= np.linalg.norm(approach)
        if approach @ towards_camera >= np.cos(np.radians(50.0)):
            break
    return GraspPose(point, approach)


def is_reachable(
    planner: GraspPlanner, arm: ArmName, target: GraspPose, q: JointConfiguration
) -> bool:
    """The oracle: a grasp is reachable when an exhaustive search finds a whole plan for
    it, from four times the planner's seeds plus as many uniform random ones.
    """
    chain = planner.cell.arms[arm]
    rng = np.random.default_rng(1)
    library = list(planner.ik.seeds(arm, q, target, restarts=_ORACLE_RESTARTS))
    seeds = [*library, *(rng.uniform(chain.lower, chain.upper) for _ in range(_ORACLE_RESTARTS))]
    try:
        planner.plan(arm, target, q, seeds=seeds)
    except PlanningError:
        return False
    return True


def limit_violation(chain: ArmChain, trajectory: ArmTrajectory, rate_hz: float = 1000.0) -> float:
    """Largest excess over any limit, relative to that limit (0 when all are respected).

    Jerk is the finite difference of the sampled accelerations. A relative excess
    below ``_NUMERICAL_TOLERANCE`` is floating-point rounding of a limit that
    ruckig reaches exactly, amplified by that finite difference (seen: 3.5e-9).
    """
    samples = trajectory.sample(rate_hz)
    excess: list[float] = [
        float(np.max(chain.lower - samples.position)),
        float(np.max(samples.position - chain.upper)),
        float(np.max(np.abs(samples.velocity) / chain.max_velocity)) - 1.0,
        float(np.max(np.abs(samples.acceleration) / chain.max_acceleration)) - 1.0,
    ]
    if len(samples.time_s) > 1:
        jerk = np.diff(samples.acceleration, axis=0) / np.diff(samples.time_s)[:, None]
        excess.append(float(np.max(np.abs(jerk) / chain.max_jerk)) - 1.0)
    worst = max(float(e) for e in excess)
    return worst if worst > _NUMERICAL_TOLERANCE else 0.0


def _collides(planner: GraspPlanner, plan: GraspPlan, q: FloatArray) -> bool:
    """Independent check along the timed trajectory (every 5 ms of the 1 kHz samples),
    not the planner's own sampling."""
    samples = plan.trajectory.sample(1000.0)
    return any(
        not planner.checker.is_clear(planner.cell.with_arm(q, plan.arm, q_arm))
        for q_arm in samples.position[::5]
    )


def run_arms_bench(cell: CellModel, count: int, seed: int) -> ArmsBenchResult:
    planner = GraspPlanner(cell)
    arm, q = planner.holding_configuration()
    rng = np.random.default_rng(seed)
    times: list[float] = []
    successes = violations = collisions = rejected = 0
    worst = 0.0
    targets: list[GraspPose] = []
    while len(targets) < count:
        target = sample_grasp_target(cell, rng)
        if is_reachable(planner, arm, target, q):
            targets.append(target)
        else:
            rejected += 1
    for target in targets:
        started = time.perf_counter()
        try:
            plan = planner.plan(arm, target, q)
        except PlanningError:
            times.append((time.perf_counter() - started) * 1e3)
            continue
        times.append((time.perf_counter() - started) * 1e3)
        successes += 1
        excess = limit_violation(cell.arms[arm], plan.trajectory)
        worst = max(worst, excess)
        violations += excess > 0
        collisions += _collides(planner, plan, q)
    baseline_times: list[float] = []
    baseline_successes = 0
    chain = cell.arms[arm]
    baseline_rng = np.random.default_rng(seed + 1)
    for target in targets:
        seeds = [baseline_rng.uniform(chain.lower, chain.upper) for _ in range(16)]
        started = time.perf_counter()
        try:
            planner.plan(arm, target, q, seeds=seeds)
            baseline_successes += 1
        except PlanningError:
            pass
        baseline_times.append((time.perf_counter() - started) * 1e3)
    ordered = sorted(times)
    return ArmsBenchResult(
        targets=count,
        ik_success_rate=successes / count,
        median_plan_ms=statistics.median(ordered),
        p95_plan_ms=ordered[min(len(ordered) - 1, int(np.ceil(0.95 * len(ordered))) - 1)],
        max_limit_violation=worst,
        collisions=collisions,
        rejected_unreachable=rejected,
        baseline={
            "ik_success_rate": baseline_successes / count,
            "median_plan_ms": statistics.median(baseline_times),
        },
    )
