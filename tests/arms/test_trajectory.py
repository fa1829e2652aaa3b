from __future__ import annotations

import itertools

import numpy as np
import pytest
from unfold_towel.arms.bench import limit_violation
from unfold_towel.arms.errors import LimitError
from unfold_towel.arms.model import CellModel
from unfold_towel.arms.trajectory import ArmTrajectory, plan_segment


def test_random_moves_respect_every_limit_at_1khz(cell: CellModel) -> None:
    chain = cell.arms["left"]
    rng = np.random.default_rng(3)
    for _ in range(20):
        waypoints = [rng.uniform(chain.lower, chain.upper) for _ in range(3)]
        scale = float(rng.uniform(0.2, 1.0))
        segments = tuple(
            plan_segment(chain, f"s{i}", a, b, scale)
            for i, (a, b) in enumerate(itertools.pairwise(waypoints))
        )
        trajectory = ArmTrajectory("left", chain.joint_names, segments)
        samples = trajectory.sample(1000.0)
        assert np.allclose(samples.position[0], waypoints[0])
        assert np.allclose(samples.position[-1], waypoints[-1])
        assert np.allclose(samples.velocity[[0, -1]], 0.0, atol=1e-9)
        # Scaled limits must hold too, not only the configured ones.
        assert np.all(np.abs(samples.velocity) <= chain.max_velocity * scale + 1e-9)
        jerk = np.diff(samples.acceleration, axis=0) / 1e-3
        assert np.all(np.abs(jerk) <= chain.max_jerk * scale * (1 + 1e-6) + 1e-6)
        assert limit_violation(chain, trajectory) == 0.0


def test_joints_move_in_proportion(cell: CellModel) -> None:
    """Phase synchronisation: every sample lies on the joint-space line of its segment."""
    chain = cell.arms["right"]
    start, goal = chain.home, chain.home + np.array([0.8, -0.3, 0.2, 0.5, -0.4, 1.0])
    samples = ArmTrajectory(
        "right", chain.joint_names, (plan_segment(chain, "x", start, goal),)
    ).sample(1000.0)
    fraction = (samples.position - start) / (goal - start)
    assert np.allclose(fraction, fraction[:, :1], atol=1e-6)


def test_out_of_limit_goal_is_refused(cell: CellModel) -> None:
    chain = cell.arms["left"]
    goal = chain.home.copy()
    goal[1] = 1.5  # shoulder lift above its upper limit of 1.0
    with pytest.raises(LimitError, match="outside the joint limits"):
        plan_segment(chain, "to bad", chain.home, goal)
