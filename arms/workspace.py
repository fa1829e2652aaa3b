"""The workspace box every TCP must stay in: checked by the planner while it chooses a
path, and again by the safety layer before anything moves."""

from __future__ import annotations

import numpy as np
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import ArmName, WorkspaceConfig
from unfold_towel.geometry import FloatArray


def box_bounds(box: WorkspaceConfig) -> tuple[FloatArray, FloatArray]:
    low = np.array([box.x_range_m[0], box.y_range_m[0], box.z_range_m[0]])
    high = np.array([box.x_range_m[1], box.y_range_m[1], box.z_range_m[1]])
    return low, high


def first_outside(
    cell: CellModel, arm: ArmName, q_arm_samples: FloatArray, box: WorkspaceConfig
) -> tuple[int, FloatArray] | None:
    """The first sample (index, TCP position) whose TCP leaves ``box``, if any."""
    low, high = box_bounds(box)
    home = cell.home()
    for k, q_arm in enumerate(q_arm_samples):
        tcp = cell.tcp_pose(cell.with_arm(home, arm, q_arm), arm)[:3, 3]
        if np.any(tcp < low) or np.any(tcp > high):
            return k, tcp
    return None
