"""The directions the free gripper approaches a point from, on the real planner."""

from __future__ import annotations

import numpy as np
from unfold_towel.arms.errors import PlanningError
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.ik import GraspPose
from unfold_towel.configs.cell import CellConfig
from unfold_towel.geometry import JointConfiguration
from unfold_towel.tasks.approach import approach_directions


def _reachable(
    planner: GraspPlanner, q: JointConfiguration, point: np.ndarray, camera: np.ndarray
) -> list[bool]:
    reached = []
    for approach in approach_directions(point, camera):
        try:
            planner.plan("right", GraspPose(point, approach), q)
        except PlanningError:
            reached.append(False)
        else:
            reached.append(True)
    return reached


def test_from_behind_first_and_from_below_last(config: CellConfig) -> None:
    point = np.array([0.6, 0.0, 1.1])
    camera = np.asarray(config.camera.pose_in_base.xyz)
    directions = approach_directions(point, camera)
    assert np.allclose(np.linalg.norm(directions, axis=1), 1.0)
    towards_camera = (camera - point) / np.linalg.norm(camera - point)
    assert directions[0] @ towards_camera > 0.99
    assert all(d[2] <= 1e-9 for d in directions[:7])  # level or pointing down
    assert all(d[2] > 0.5 for d in directions[7:])  # pointing up: from below


def test_cloth_close_below_the_holder_is_reached_from_below(
    config: CellConfig, planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    """A quarter of a metre below the holder and 10 cm beside it, where a small towel's
    neighbouring corner hangs: from behind, beside or above, the free arm's forearm or
    wrist comes within clearance of the holder; from below it keeps under it."""
    hold = planner.cell.tcp_pose(q_hold, "left")[:3, 3]
    point = hold + np.array([0.03, -0.1, -0.25])
    reached = _reachable(planner, q_hold, point, np.asarray(config.camera.pose_in_base.xyz))
    assert not any(reached[:7]), reached
    assert any(reached[7:]), reached
