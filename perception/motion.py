"""Whether the towel moved between two frames of the same view.

A towel let go by one gripper, carried or turned swings and creeps for a while:
cloth sliding off a layer, a fold falling open. A grasp planned on a frame of it
still moving closes where the cloth was, centimetres from where it is (simulated
episodes after a release: cloth 4-18 cm from where the frame had it by the time
the fingers closed, grasps closing on nothing). Comparing two frames a moment
apart tells a still towel from a moving one without any model of the cloth.
"""

from __future__ import annotations

import numpy as np
from unfold_towel.errors import PerceptionError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.params import PerceptionParams
from unfold_towel.perception.segmentation import BoolImage, segment_towel, validate_frame

MOVED_DEPTH_M = 0.03
"""A pixel of the towel in both frames whose depth changed by more than this moved: a
structured-light sensor's depth comes in steps of about 1 cm at 1.5 m (1/8 pixel of
disparity), and noise flips a pixel by a step or two from frame to frame."""


def towel_mask(
    frame: DepthFrame,
    grasp_pixel: tuple[float, float],
    grasp_point_camera_m: FloatArray | None,
    params: PerceptionParams | None = None,
) -> BoolImage | None:
    """The towel's visible surface, or None where the frame shows none (an empty frame, no
    towel below the gripper): what perception would refuse, it reports itself."""
    try:
        validate_frame(frame, grasp_pixel)
        params = params or PerceptionParams()
        return segment_towel(frame, grasp_pixel, grasp_point_camera_m, params).mask
    except PerceptionError:
        return None


def moved_fraction(
    before: DepthFrame, before_mask: BoolImage, after: DepthFrame, after_mask: BoolImage
) -> float:
    """The share of the towel's pixels, in either frame, that changed between the two:
    cloth in one frame and not the other, or nearer or farther by MOVED_DEPTH_M. Both
    frames come from one camera, the gripper holding the towel where it was."""
    # A dropout is no reading, not a move: the sensor loses pixels at random.
    both = before_mask & after_mask & (before.depth_m > 0) & (after.depth_m > 0)
    step = np.abs(before.depth_m - after.depth_m) > np.float32(MOVED_DEPTH_M)
    changed = (before_mask ^ after_mask) | (both & step)
    return float(changed.sum()) / max(int((before_mask | after_mask).sum()), 1)
