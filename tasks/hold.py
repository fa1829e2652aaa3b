"""Where gripper A holds the towel, as perception needs it: a pixel and a point in the camera.

On a cell this is forward kinematics of the holding arm; until the task drives the arms,
it is the cell's configured hold pose, which the holding arm is sent to.
"""

from __future__ import annotations

from unfold_towel.configs.cell import CellConfig
from unfold_towel.geometry import FloatArray, invert_pose, transform_points


def grasp_from_cell(cell: CellConfig, camera_in_base: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The holding TCP through the camera model, as forward kinematics gives it on a cell."""
    point = transform_points(invert_pose(camera_in_base), cell.hold.tcp_in_base.matrix[:3, 3])[0]
    pixel = cell.camera.camera_info.intrinsics.project(point)[0]
    return pixel, point
