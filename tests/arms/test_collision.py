from __future__ import annotations

import numpy as np
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.model import CellModel
from unfold_towel.geometry import JointConfiguration


def test_swept_check_is_sound_against_dense_sampling(
    cell: CellModel, planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    """Conservative advancement may skip most of a line, but where it passes a line,
    1000 samples along it all keep every clearance less half a step; and it refuses
    every line on which dense sampling finds a real contact."""
    step = cell.config.planning.collision_step_m
    chain = cell.arms["right"]
    rng = np.random.default_rng(5)
    passed = refused = 0
    while passed + refused < 30:
        start, goal = (rng.uniform(chain.lower, chain.upper) / 2 for _ in range(2))
        ends = [cell.with_arm(q_hold, "right", q) for q in (start, goal)]
        if not all(planner.checker.is_clear(q) for q in ends):
            continue
        broke = planner.checker.first_break_on_line("right", q_hold, start, goal, step)
        dense = [
            cell.with_arm(q_hold, "right", start + s * (goal - start))
            for s in np.linspace(0.0, 1.0, 1000)
        ]
        if broke is None:
            passed += 1
            worst = min(float(planner.checker.clearance_slacks(q).min()) for q in dense)
            assert worst >= -step / 2 - 1e-9
        else:
            refused += 1
            q_break = cell.with_arm(q_hold, "right", start + broke * (goal - start))
            assert float(planner.checker.clearance_slacks(q_break).min()) < 1e-6
    assert passed >= 5
    assert refused >= 5
