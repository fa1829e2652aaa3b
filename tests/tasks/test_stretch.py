"""The stretch: its stop rule, read from a wrist force, and how far it can go."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.arms.errors import PlanningError
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.tasks.spread import (
    HOLDER_STRETCH_M,
    PULL_LIMIT_N,
    STRETCH_FRACTIONS,
    TAUT_MIN_N,
    TAUT_TICKS,
    TautWatch,
    plan_holder_stretch,
    plan_stretch,
    pull_along,
    taut,
)


def _tcp(x: float, y: float, z: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = (x, y, z)
    return pose


def test_the_pull_is_split_towards_the_holder_and_down() -> None:
    holder, free = _tcp(0.6, 0.3, 1.2), _tcp(0.6, -0.2, 1.25)
    along, down = pull_along(np.array([0.3, 4.0, -1.5]), holder, free)
    assert along == 4.0  # the line between the grippers, level: along +y
    assert down == 1.5


def test_past_the_estimate_slack_cloth_hangs_and_taut_cloth_pulls_sideways() -> None:
    assert not taut(0.6, 1.4, True)  # a slack top edge: its weight, a little sideways
    assert not taut(2.7, 2.0, True)  # drawing tight, not yet straight
    assert taut(8.3, 0.5, True)  # straight: the pull is sideways
    assert not taut(0.9 * TAUT_MIN_N, 0.0, True)  # a light towel's noise is not tension
    assert not taut(-5.0, 0.0, True)  # pushed away from the holder is not a pull


def test_past_the_estimate_the_pull_limit_still_stops_it() -> None:
    """Drawn down as hard as sideways, the ratio never holds; the pinch slips all the same."""
    assert not taut(0.9 * PULL_LIMIT_N, PULL_LIMIT_N, True)
    assert taut(PULL_LIMIT_N, PULL_LIMIT_N, True)
    assert taut(128.4, 33.9 * 4, True)


def test_short_of_the_estimate_only_the_pull_limit_stops_it() -> None:
    assert not taut(8.3, 0.5, False)  # a corner's top edge sags taut before it is straight
    assert taut(PULL_LIMIT_N, 3.0, False)


def test_the_watch_stops_on_a_pull_held_not_on_a_spike() -> None:
    holder, free = _tcp(0.6, 0.3, 1.2), _tcp(0.6, -0.2, 1.2)
    offset = np.array([0.4, -0.3, 0.2])
    watch = TautWatch(offset, side_m=0.4)  # 0.5 m apart: past the estimate
    sideways = offset + np.array([0.0, 6.0, -1.0])
    hanging = offset + np.array([0.0, 0.5, -1.5])
    for _ in range(TAUT_TICKS - 1):
        assert watch.update(sideways, holder, free) is None
    assert watch.update(hanging, holder, free) is None  # the spike passes
    for _ in range(TAUT_TICKS - 1):
        assert watch.update(sideways, holder, free) is None
    stop = watch.update(sideways, holder, free)
    assert stop is not None

    np.testing.assert_allclose(stop, (0.5, 6.0, 1.0))


def _apart(planner: GraspPlanner, q: np.ndarray) -> float:
    model = planner.cell
    return float(
        np.linalg.norm(model.tcp_pose(q, "left")[:3, 3] - model.tcp_pose(q, "right")[:3, 3])
    )


def test_past_the_free_arms_reach_the_holder_draws_away_level_and_keeping_its_grip(
    planner: GraspPlanner, q_hold: np.ndarray
) -> None:
    """A 0.9 m side held at both corners: the free arm alone cannot spread it from the hold
    pose, the holder drawing away along the same line can."""
    stretch, _ = plan_stretch(planner, "right", q_hold, side_m=0.6)
    q = q_hold.copy()
    q[planner.cell.arms["right"].q_indices] = stretch.goal
    reached = _apart(planner, q)
    with pytest.raises(PlanningError):
        plan_stretch(planner, "right", q, side_m=0.9 / STRETCH_FRACTIONS[-1])
    move, distance = plan_holder_stretch(planner, "left", q, 0.9 - reached)
    assert distance == max(d for d in HOLDER_STRETCH_M if d <= 0.9 - reached)
    before = planner.cell.tcp_pose(q, "left")
    q[planner.cell.arms["left"].q_indices] = move.goal
    after = planner.cell.tcp_pose(q, "left")
    assert _apart(planner, q) == pytest.approx(reached + distance, abs=0.005)
    assert after[2, 3] == pytest.approx(before[2, 3], abs=0.005)  # level
    np.testing.assert_allclose(after[:3, :3], before[:3, :3], atol=0.01)  # same grip
