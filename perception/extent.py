"""How much towel a view shows.

A towel hanging from one corner turns its faces to the camera as the gripper turns
about the vertical; seen edge-on it shows its layers stacked along the view ray,
where no silhouette vertex is a corner and no edge a side. Comparing views by
the area of cloth they show picks the face-on one without any model of the cloth.
"""

from __future__ import annotations

import numpy as np
from unfold_towel.frame import DepthFrame
from unfold_towel.perception.segmentation import BoolImage


def visible_area_m2(frame: DepthFrame, mask: BoolImage) -> float:
    """The towel's area as seen, each pixel of ``mask`` counted at its depth (a pixel at
    depth z covers (z/fx)(z/fy) of a fronto-parallel plane): unlike a pixel count, it
    does not grow as the towel swings nearer the camera. A pixel with no reading (a
    dropout inside the towel) is counted at the towel's median depth."""
    if not mask.any():
        return 0.0
    depth = frame.depth_m[mask].astype(np.float64)
    valid = depth[depth > 0]
    if valid.size == 0:
        return 0.0
    depth = np.where(depth > 0, depth, np.median(valid))
    k = frame.intrinsics
    return float(np.sum(depth**2) / (k.fx_in_pixels * k.fy_in_pixels))
