"""The towel's lowest point, the classic grasp that yields a corner.

Hanging from any point, a towel's lowest point is a corner or close to one
(Osawa et al. 2007; Cusumano-Towner et al. 2011): gravity draws the farthest
cloth down. Both the corner acquisition and the baseline strategy use it.

It is taken from the point cloud, not from perception's segmentation: what
the camera sees in a slab around the gripper, below it, off the floor and the
table, and away from the free gripper, is the towel. A segmentation that
splits the towel at a sensor dropout would put the lowest point too high; the
slab does not depend on it. Flying pixels below the towel's lower border would be
lower than any cloth: only pixels with neighbours at their depth count.
"""

from __future__ import annotations

import numpy as np
from unfold_towel.configs.cell import TableConfig
from unfold_towel.errors import PerceptionError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray, invert_pose, transform_points, view_axes
from unfold_towel.perception.flying_pixels import supported

SLAB_DEPTH_M = 0.35
"""How far the towel reaches towards or away from the camera around the gripper."""
SLAB_SIDE_M = 0.7
"""How far it reaches sideways: more than a 0.9 m towel's half diagonal."""
BELOW_GRIPPER_M = 0.05
"""Points closer below the grasp than this are the fingers."""
OFF_SURFACE_M = 0.03
LOWEST_BAND_M = 0.02
"""Points this close to the lowest one are averaged, so one noisy pixel cannot pick it."""
MIN_BAND_POINTS = 5
GRIPPER_KEEP_OUT_M = 0.12
"""Around each keep-out point: the gripper's body and fingers."""


def lowest_towel_point(
    frame: DepthFrame,
    grasp_point_camera_m: FloatArray,
    table: TableConfig,
    keep_out_in_base: FloatArray,
) -> FloatArray:
    """The lowest towel point in view, in the optical frame. ``keep_out_in_base`` (k, 3):
    points of the free gripper (its TCP and flange, from forward kinematics), whose
    fingers may hang in the slab lower than a short towel."""
    if not (frame.depth_m > 0).any():
        raise PerceptionError("depth image is empty: no pixel has a reading")
    valid = supported(frame.depth_m)
    points_camera = frame.points_camera_m()[valid]
    points = transform_points(frame.camera_in_base, points_camera)
    grasp = transform_points(frame.camera_in_base, grasp_point_camera_m)[0]
    view, side = view_axes(grasp, frame.camera_in_base[:3, 3])
    offset = points - grasp
    towel = (
        (np.abs(offset @ view) <= SLAB_DEPTH_M)
        & (np.abs(offset @ side) <= SLAB_SIDE_M)
        & (offset[:, 2] < -BELOW_GRIPPER_M)
        & (points[:, 2] > OFF_SURFACE_M)
        & ~table.near(points, OFF_SURFACE_M)
    )
    for point in np.asarray(keep_out_in_base, dtype=np.float64).reshape(-1, 3):
        towel &= np.linalg.norm(points - point, axis=1) > GRIPPER_KEEP_OUT_M
    if np.count_nonzero(towel) < MIN_BAND_POINTS:
        raise PerceptionError("no towel in view below the gripper")
    z = points[towel, 2]
    band = points[towel][z <= z.min() + LOWEST_BAND_M]
    if len(band) < MIN_BAND_POINTS:  # a few stray pixels: take the lowest dense level
        order = np.sort(z)
        band = points[towel][z <= order[MIN_BAND_POINTS - 1] + LOWEST_BAND_M]
    lowest = np.median(band, axis=0)
    result: FloatArray = transform_points(invert_pose(frame.camera_in_base), lowest)[0]
    return result
