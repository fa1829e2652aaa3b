"""The depth frame every backend delivers and perception consumes.

One value type, so that a frame is never passed around as a bare array whose
units, invalid marker and camera have to be remembered by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from unfold_towel.geometry import CameraIntrinsics, HomogeneousMatrix

DepthImage = npt.NDArray[np.float32]
"""(height, width) depth along the optical axis in metres; 0 where the sensor gave nothing."""


@dataclass(frozen=True)
class DepthFrame:
    """One capture: metric depth, the camera that took it and where that camera was."""

    depth_m: DepthImage
    intrinsics: CameraIntrinsics
    camera_in_base: HomogeneousMatrix
    frame_id: str
    stamp_s: float

    def __post_init__(self) -> None:
        expected = (self.intrinsics.height_in_pixels, self.intrinsics.width_in_pixels)
        if self.depth_m.shape != expected:
            raise ValueError(
                f"depth image is {self.depth_m.shape[1::-1]} pixels (w, h) "
                f"but the intrinsics describe {expected[::-1]}"
            )
