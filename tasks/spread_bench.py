"""``unfold-towel bench spread``: how far the robot's own "it is spread" can be trusted.

The task ends DONE on :func:`~unfold_towel.tasks.spread.check_spread` alone, so a
check fooled by a towel held at the wrong point is a false success on a real
cell. Here the free gripper is sent, from simulation ground truth, to a chosen
point of a towel hanging from a corner: a neighbouring corner (the one case
that should pass), a point on a side a hand's width short of it, the opposite
corner (what lowest-point regrasping takes), a point midway along a side, a
point inside the towel, or a point round the neighbouring corner, a hand's width
down the next side (the near miss grasps of corners in view most often make).
Then, as the task would (carrying the towel into
reach first when it must), it spreads the towel level with the holder, lets it
settle, stretches it slowly towards a side length believed from a noisy
estimate until the wrist sensor says the cloth pulls taut, lets it settle
again, takes a frame and asks the check. Ground truth says whether the towel really hangs
from two neighbouring corners, spread and open (:meth:`SimWorld.judge`); the
bench counts where the two disagree.
"""

from __future__ import annotations

import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from unfold_towel.arms.carry import plan_carry
from unfold_towel.arms.errors import PlanningError
from unfold_towel.arms.grasp_plan import GraspPlan, GraspPlanner
from unfold_towel.arms.ik import GraspPose
from unfold_towel.configs.cell import ArmName, CellConfig
from unfold_towel.robots.interface import Cell, MotionStatus
from unfold_towel.robots.sim.backend import SimWorld, sim_cell
from unfold_towel.tasks.approach import approach_directions
from unfold_towel.tasks.episode_bench import planner_for
from unfold_towel.tasks.spread import (
    TOP_STRAIGHT_FRACTION,
    TautWatch,
    check_spread,
    plan_spread,
    plan_stretch,
    spread_distances,
)
from unfold_towel.tasks.unfold import TICK_S

CASES = ("neighbour", "short_of_corner", "opposite", "mid_side", "inside", "past_corner")
TAUT_TOP_OUTSIDE_FRACTION = 0.03
"""The baseline check's allowance for cloth beyond the grippers."""


@dataclass(frozen=True)
class SpreadCase:
    seed: int
    case: str
    outcome: str
    """``checked``, or why the case never reached the check (unreachable, missed...)."""
    neighbours_held: bool
    """Ground truth after the spread: two neighbouring corners held, far enough apart."""
    unfolded: bool
    """Ground truth: that, and the towel hangs open below them (what the check should
    say)."""
    believed: bool
    """The check said spread."""
    reason: str
    carried: bool = False
    """The point was out of the free arm's reach until the holder carried the towel."""
    taut_top_believed: bool = False
    """The baseline, the check as it was before it looked at the bottom: a taut top edge
    and under 3% of the cloth beyond the grippers."""


def _target_ab(case: str, size: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """Where on the towel to grasp, in towel coordinates, and the side length the robot
    would believe it spreads (the side the point lies on, else either)."""
    side = int(rng.integers(2))  # 0: along the width to (w, 0); 1: along the height
    length = float(size[side])
    along = np.zeros(2)
    if case == "neighbour":
        along[side] = length
    elif case == "short_of_corner":
        along[side] = length - rng.uniform(0.07, 0.12)
    elif case == "past_corner":  # round the corner, down the next side
        along[side] = length
        along[1 - side] = rng.uniform(0.07, 0.12)
    elif case == "mid_side":
        along[side] = rng.uniform(0.3, 0.7) * length
    elif case == "opposite":
        along = size.copy()
    else:
        along = rng.uniform(0.3, 0.7, size=2) * size
    return along, length * rng.uniform(0.9, 1.05)


def run_case(config: CellConfig, seed: int, case: str) -> SpreadCase:
    planner = planner_for(config)
    model = planner.cell
    free, q = planner.holding_configuration()
    holder: ArmName = config.hold.arm
    world = SimWorld(config, model, q, seed)
    cell = sim_cell(world)
    rng = np.random.default_rng([seed, CASES.index(case)])
    towel = world.cloth.towel
    size = np.array([towel.width_m, towel.height_m])
    target_ab, believed_side = _target_ab(case, size, rng)
    vertex = int(np.argmin(np.linalg.norm(world.towel_ab - target_ab, axis=1)))
    point = world.cloth.vertices()[vertex]

    carried = False

    def done(outcome: str, reason: str) -> SpreadCase:
        truth = world.judge()
        return SpreadCase(
            seed, case, outcome, truth.neighbours_held, truth.unfolded, False, reason, carried
        )

    camera = config.camera.pose_in_base.xyz
    timeout = config.task.motion_timeout_margin_s
    plan = _grasp_plan(planner, free, world.q, point, camera)
    if plan is None:
        # As the task does: carry the towel into reach, let it settle, grasp from there.
        floor = config.safety.workspace.z_range_m[0]
        try:
            carry = plan_carry(
                planner,
                holder,
                world.q,
                [point],
                lambda p: approach_directions(p, camera),
                max_drop_m=float(world.cloth.vertices()[:, 2].min()) - floor,
            )
        except PlanningError:
            return done("unreachable", "no grasp plan to the point, nor after a carry")
        move, carried = carry.holder_trajectory, True
        cell.arms[holder].execute(move).wait(move.duration_s + timeout)
        world.advance(config.task.settle_s)
        plan = _grasp_plan(planner, free, world.q, world.cloth.vertices()[vertex], camera)
        if plan is None:
            return done("unreachable", "carried, but the point settled out of reach")
    to_grasp, retreat = plan.trajectory.split(3)
    if cell.arms[free].execute(to_grasp).wait(to_grasp.duration_s + timeout) is not (
        MotionStatus.SUCCEEDED
    ):
        return done("motion failed", "reach")
    tare = cell.arms[free].wrench().force_n
    cell.grippers[free].close().wait(config.task.gripper_timeout_s)
    if not cell.grippers[free].holding():
        return done("missed", "the gripper closed on nothing")
    cell.arms[free].execute(retreat).wait(retreat.duration_s + timeout)
    apart = float(
        np.linalg.norm(
            model.tcp_pose(world.q, free)[:3, 3] - model.tcp_pose(world.q, holder)[:3, 3]
        )
    )
    distances = spread_distances(apart, believed_side)
    try:
        spread, _ = plan_spread(planner, free, world.q, distances, "spread")
    except PlanningError as error:
        return done("cannot spread", str(error))
    cell.arms[free].execute(spread).wait(spread.duration_s + timeout)
    world.advance(config.task.settle_s)
    stretch = _stretch(planner, cell, world, free, holder, believed_side, tare)
    world.advance(config.task.settle_s)
    frame = cell.camera.capture(config.task.capture_timeout_s)
    check = check_spread(
        frame,
        model.tcp_pose(world.q, holder),
        model.tcp_pose(world.q, free),
        cell.grippers[free].holding(),
        believed_side,
        config.table,
        arm_distance=lambda points: model.arm_distance(world.q, points),
    )
    truth = world.judge()
    taut_top = (
        check.top_straight_fraction >= TOP_STRAIGHT_FRACTION
        and check.outside_fraction <= TAUT_TOP_OUTSIDE_FRACTION
    )
    return SpreadCase(
        seed,
        case,
        "checked",
        truth.neighbours_held,
        truth.unfolded,
        check.spread,
        f"{stretch}; {check.reason}",
        carried,
        taut_top,
    )


def _stretch(
    planner: GraspPlanner,
    cell: Cell,
    world: SimWorld,
    free: ArmName,
    holder: ArmName,
    side_m: float,
    tare: np.ndarray,
) -> str:
    """The task's stretch, polled at its tick: on until the cloth pulls taut."""
    model = planner.cell
    try:
        trajectory, distance = plan_stretch(planner, free, world.q, side_m)
    except PlanningError as error:
        return f"cannot stretch ({error})"
    motion = cell.arms[free].execute(trajectory)
    watch = TautWatch(tare, side_m)
    while motion.status is MotionStatus.RUNNING:
        holder_tcp, free_tcp = model.tcp_pose(world.q, holder), model.tcp_pose(world.q, free)
        stop = watch.update(cell.arms[free].wrench().force_n, holder_tcp, free_tcp)
        if stop is not None:
            motion.cancel()
            return f"taut {stop[0]:.2f} m apart, pulling {stop[1]:.1f} N"
        world.advance(TICK_S)
    return f"stretched to {distance:.2f} m, not taut"


def _grasp_plan(
    planner: GraspPlanner, free: ArmName, q: np.ndarray, point: np.ndarray, camera: Any
) -> GraspPlan | None:
    for approach in approach_directions(point, camera):
        try:
            return planner.plan(free, GraspPose(point, approach), q)
        except PlanningError:
            continue
    return None


def _run(job: tuple[CellConfig, int, str]) -> SpreadCase:
    try:
        return run_case(*job)
    except Exception as error:  # recorded per case rather than losing a long run
        return SpreadCase(job[1], job[2], "error", False, False, False, repr(error))


def _confusion(checked: list[SpreadCase], said: list[bool]) -> dict[str, Any]:
    tp = sum(c.unfolded and b for c, b in zip(checked, said, strict=True))
    fp = sum(b and not c.unfolded for c, b in zip(checked, said, strict=True))
    fn = sum(c.unfolded and not b for c, b in zip(checked, said, strict=True))
    return {
        "true_spread": tp,
        "false_spread": fp,
        "missed_spread": fn,
        "true_not_spread": len(checked) - tp - fp - fn,
        "precision": round(tp / (tp + fp), 4) if tp + fp else None,
        "recall": round(tp / (tp + fn), 4) if tp + fn else None,
    }


def run_spread_bench(config: CellConfig, count: int, seed: int, jobs: int = 1) -> dict[str, Any]:
    corner_start = config.sim.model_copy(update={"start": "corner"})
    config = config.model_copy(update={"sim": corner_start})
    work = [(config, s, case) for s in range(seed, seed + count) for case in CASES]
    cases: list[SpreadCase] = []
    with ProcessPoolExecutor(max(jobs, 1)) as pool:
        for result in pool.map(_run, work):
            cases.append(result)
            print(
                f"[{len(cases)}/{len(work)}] seed {result.seed} {result.case}: {result.outcome}, "
                f"truth {'spread' if result.unfolded else 'not spread'}, "
                f"check {'spread' if result.believed else 'not spread'}: {result.reason}",
                file=sys.stderr,
                flush=True,
            )
    checked = [c for c in cases if c.outcome == "checked"]
    return {
        "seed": seed,
        "count": count,
        "checked": len(checked),
        **_confusion(checked, [c.believed for c in checked]),
        "baseline_taut_top": _confusion(checked, [c.taut_top_believed for c in checked]),
        "per_case": {
            case: {
                "checked": sum(c.case == case for c in checked),
                "neighbours_held": sum(c.case == case and c.neighbours_held for c in checked),
                "truly_spread": sum(c.case == case and c.unfolded for c in checked),
                "check_says_spread": sum(c.case == case and c.believed for c in checked),
                "carried_into_reach": sum(c.case == case and c.carried for c in cases),
                "not_checked": dict(
                    Counter(c.outcome for c in cases if c.case == case and c.outcome != "checked")
                ),
            }
            for case in CASES
        },
        "cases": [asdict(c) for c in cases],
    }
