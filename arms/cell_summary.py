"""A person-readable summary of a loaded cell, for ``--check``.

Besides listing what was loaded, it proves the cell usable: the home
configuration must be collision-free and gripper A must reach its hold pose.
"""

from __future__ import annotations

import numpy as np
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.model import CellModel


def describe_cell(cell: CellModel) -> str:
    config = cell.config
    planner = GraspPlanner(cell)
    hold = config.hold
    _, q_hold = planner.holding_configuration()
    lines = [f"cell: {config.name} (backend: {config.backend}, base frame: {config.base_frame})"]
    for name, chain in cell.arms.items():
        arm = config.arms[name]
        lines.append(
            f"arm {name}: model {arm.model} "
            f"({config.models[arm.model].urdf}), {chain.dof} joints, "
            f"tcp frame {chain.tcp_frame}"
        )
        lines.append(f"  {'joint':<28}{'position [rad]':>22}{'vel':>7}{'acc':>7}{'jerk':>7}")
        for i, joint in enumerate(chain.joint_names):
            lines.append(
                f"  {joint:<28}{f'[{chain.lower[i]:+.3f}, {chain.upper[i]:+.3f}]':>22}"
                f"{chain.max_velocity[i]:>7.2f}{chain.max_acceleration[i]:>7.2f}"
                f"{chain.max_jerk[i]:>7.1f}"
            )
    camera = config.camera
    k = camera.camera_info.intrinsics
    xyz = np.round(camera.pose_in_base.xyz, 3).tolist()
    lines.append(
        f"camera {camera.camera_info.camera_name}: {k.width_in_pixels}x"
        f"{k.height_in_pixels}, fx {k.fx_in_pixels:.1f}, fy {k.fy_in_pixels:.1f}, "
        f"frame {camera.frame_id} at {xyz} m"
    )
    table = config.table
    lines.append(
        f"table: top at {table.height_m} m, x {list(table.x_range_m)}, y {list(table.y_range_m)}"
    )
    hold_xyz = np.round(cell.tcp_pose(q_hold, hold.arm)[:3, 3], 3).tolist()
    lines.append(f"hold: gripper {hold.arm} reaches its hold pose at {hold_xyz} m")
    lines.append(
        f"collision: {len(cell.collision_model.geometryObjects)} envelopes, "
        f"{planner.checker.pair_count} pairs checked, "
        f"{len(planner.checker.contact_only_pairs)} checked for contact only (closer than "
        f"their clearance at home), {len(planner.checker.disabled_pairs)} disabled "
        "(overlapping at home)"
    )
    return "\n".join(lines)
