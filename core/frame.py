"""The depth frame every backend delivers and perception consumes.

One value type, so that a frame is never passed around as a bare array whose
units, invalid marker and camera have to be remembered by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from unfold_towel.errors import PerceptionError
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
        shape = getattr(self.depth_m, "shape", None)
        if shape is None or len(shape) != 2:
            raise PerceptionError(f"depth image must be a 2-D array, got shape {shape}")
        if shape != expected:
            raise PerceptionError(
                f"depth image is {shape[1]}x{shape[0]} pixels but the intrinsics "
                f"describe {expected[1]}x{expected[0]}"
            )

    def summary(self) -> str:
        """One line for people bringing a camera up: size, focal lengths, valid depth."""
        k, seen = self.intrinsics, self.depth_m[self.depth_m > 0]
        valid = f"depth {seen.min():.3f} to {seen.max():.3f} m" if seen.size else "no depth"
        return (
            f"{k.width_in_pixels}x{k.height_in_pixels}, fx {k.fx_in_pixels:.1f} "
            f"fy {k.fy_in_pixels:.1f}, {seen.size} px with depth, {valid}"
        )

    def points_camera_m(self) -> npt.NDArray[np.float64]:
        """(h, w, 3) every pixel's point in the optical frame (z = 0 where depth is 0)."""
        h, w = self.depth_m.shape
        v, u = np.mgrid[0:h, 0:w]
        pixels = np.stack([u.ravel(), v.ravel()], axis=1)
        return self.intrinsics.deproject(pixels, self.depth_m.ravel()).reshape(h, w, 3)
