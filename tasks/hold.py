"""Where gripper A holds the towel, as perception needs it: a pixel and a point in the camera.

On a running cell it is forward kinematics of the holding arm's measured joints;
for a recorded frame it is the cell's configured hold pose, which the holding
arm is sent to.
"""

from __future__ import annotations

from unfold_towel.configs.cell import CellConfig
from unfold_towel.geometry import (
    CameraIntrinsics,
    FloatArray,
    HomogeneousMatrix,
    invert_pose,
    transform_points,
)


def tcp_in_camera(
    tcp_in_base: HomogeneousMatrix, camera_in_base: HomogeneousMatrix, intrinsics: CameraIntrinsics
) -> tuple[FloatArray, FloatArray]:
    """The TCP's pixel and its point in the optical frame."""
    point = transform_points(invert_pose(camera_in_base), tcp_in_base[:3, 3])[0]
    return intrinsics.project(point)[0], point


def grasp_from_cell(cell: CellConfig, camera_in_base: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The configured hold pose through the camera model."""
    return tcp_in_camera(
        cell.hold.tcp_in_base.matrix, camera_in_base, cell.camera.camera_info.intrinsics
    )
