"""The towel's lowest point, the classic grasp that yields a corner.

Hanging from any point, a towel's lowest point is a corner or close to one
(Osawa et al. 2007; Cusumano-Towner et al. 2011): gravity draws the farthest
cloth down. Both the corner acquisition and the baseline strategy use it.
"""

from __future__ import annotations

import numpy as np
from unfold_towel.errors import PerceptionError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.params import PerceptionParams
from unfold_towel.perception.segmentation import segment_towel, validate_frame

SLAB_M = 0.35
LOWEST_BAND_M = 0.02
"""Points this close to the lowest one are averaged, so one noisy pixel cannot pick it."""


def lowest_towel_point(
    frame: DepthFrame, grasp_pixel: tuple[float, float], grasp_point_camera_m: FloatArray
) -> FloatArray:
    """The towel's lowest visible point along gravity, in the optical frame."""
    validate_frame(frame, grasp_pixel)
    segmentation = segment_towel(frame, grasp_pixel, grasp_point_camera_m, PerceptionParams())
    # Holes filled into the mask have no reading; only measured points can be lowest.
    points = frame.points_camera_m()[segmentation.mask & (frame.depth_m > 0)]
    # A hanging towel spreads little in depth around its grasp point; what lies farther
    # (a table face the mask ran into) is not towel.
    points = points[np.abs(points[:, 2] - grasp_point_camera_m[2]) <= SLAB_M]
    if len(points) == 0:
        raise PerceptionError("no towel in view below the gripper")
    down = frame.camera_in_base[:3, :3].T @ np.array([0.0, 0.0, -1.0])
    height = points @ down
    low = points[height >= height.max() - LOWEST_BAND_M]
    result: FloatArray = np.median(low, axis=0)
    return result
