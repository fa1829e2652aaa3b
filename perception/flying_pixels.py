"""Which depth pixels are surface, not flying pixels.

A structured-light sensor returns some pixels along a depth discontinuity at a
depth between the near surface and the far one (flying pixels). Below a hanging
towel they lie on rays past its lower border, lower than any of its cloth, so a
lowest point or a hanging depth taken over all pixels is taken over them. They
stand alone in depth, a surface does not.
"""

from __future__ import annotations

import numpy as np
from unfold_towel.frame import DepthImage
from unfold_towel.perception.segmentation import BoolImage

SUPPORT_DEPTH_M = 0.02
"""A neighbour this close in depth supports a pixel: neighbouring cloth pixels at 1.5 m
lie about 3 mm apart, more only where the cloth is seen nearly edge-on."""
MIN_SUPPORT = 2
"""Of the eight neighbours: a pixel on the towel's lower border has five cloth
neighbours, a corner's tip two or three; two flying pixels side by side seldom
land within ``SUPPORT_DEPTH_M`` of each other and of a third."""


def supported(depth_m: DepthImage) -> BoolImage:
    """Pixels with a reading and at least ``MIN_SUPPORT`` of their 8 neighbours at their
    depth."""
    padded = np.pad(depth_m, 1)
    h, w = depth_m.shape
    count = np.zeros(depth_m.shape, dtype=np.int8)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr or dc:
                other = padded[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w]
                count += (other > 0) & (np.abs(other - depth_m) <= SUPPORT_DEPTH_M)
    result: BoolImage = (depth_m > 0) & (count >= MIN_SUPPORT)
    return result
