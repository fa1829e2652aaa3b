"""Ground truth of a simulated frame: what the judge knows and the pipeline never sees."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from unfold_towel.geometry import (
    CameraIntrinsics,
    FloatArray,
    HomogeneousMatrix,
    invert_pose,
    transform_points,
)

if TYPE_CHECKING:
    from unfold_towel.frame import DepthFrame
    from unfold_towel.robots.sim.hanging import Hanging

CORNER_NAMES = ("held", "neighbour_a", "neighbour_b", "opposite")
"""In towel coordinates: (0, 0), (width, 0), (0, height), (width, height)."""
CORNER_VISIBLE_WITHIN_M = 0.02
"""A corner counts as visible when some visible towel pixel lies this close to it on the towel."""


@dataclass(frozen=True)
class CornerTruth:
    name: str
    towel_ab: tuple[float, float]
    position_in_base: tuple[float, float, float]
    pixel: tuple[float, float] | None
    """None when the corner is behind the camera plane."""
    visible: bool


@dataclass(frozen=True)
class EdgeTruth:
    """A visible stretch of the towel's outline or of a fold, as the camera sees it."""

    kind: str
    """"outline" or "fold"."""
    pixels: FloatArray
    """(k, 2) polyline (u, v)."""
    points_in_camera: FloatArray
    """(k, 3) the same polyline in the optical frame."""
    towel_ab: FloatArray
    """(k, 2) the same polyline on the unfolded towel, in the towel's (a, b) coordinates."""
    layer: int


@dataclass(frozen=True)
class LayerTruth:
    """A flat piece of towel: its outline on the unfolded towel and its rank from the back."""

    polygon_ab: FloatArray
    rank: int


@dataclass(frozen=True)
class FrameTruth:
    towel_size_m: tuple[float, float]
    """Width along a, height along b."""
    held_corner: str
    """The held corner in the towel's grid naming (a Corner name)."""
    gripper_pixel: tuple[float, float]
    corners: tuple[CornerTruth, ...]
    towel_ab: np.ndarray = field(repr=False)
    """(h, w, 2) float32 towel coordinates of visible towel pixels, NaN elsewhere."""
    layers: tuple[LayerTruth, ...] = ()
    edges: tuple[EdgeTruth, ...] = ()
    junctions: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    """(j, 2) pixels where visible edges meet."""
    source: str = "physics"

    @property
    def towel_mask(self) -> np.ndarray:
        mask: np.ndarray = np.isfinite(self.towel_ab[..., 0])
        return mask


@dataclass(frozen=True)
class SimulatedFrame:
    """A sensor frame, what was really there, and (for physics) how the towel came to hang."""

    frame: DepthFrame
    truth: FrameTruth
    hanging: Hanging | None = None


def corner_truths(
    corner_positions_in_base: FloatArray,
    towel_size_m: tuple[float, float],
    towel_ab: np.ndarray,
    camera_in_base: HomogeneousMatrix,
    intrinsics: CameraIntrinsics,
) -> tuple[CornerTruth, ...]:
    """The four corners (in CORNER_NAMES order) with their pixels and visibility."""
    width, height = towel_size_m
    corner_ab = np.array([[0.0, 0.0], [width, 0.0], [0.0, height], [width, height]])
    in_camera = transform_points(invert_pose(camera_in_base), corner_positions_in_base)
    _h, _w = towel_ab.shape[:2]
    result = []
    for name, ab, position, point in zip(
        CORNER_NAMES, corner_ab, corner_positions_in_base, in_camera, strict=True
    ):
        pixel = None
        near = False
        if point[2] > 0:
            uv = intrinsics.project(point)[0]
            pixel = (float(uv[0]), float(uv[1]))
            # Towel points this close in 3D project within this many pixels.
            reach = int(np.ceil(CORNER_VISIBLE_WITHIN_M * intrinsics.fx_in_pixels / point[2])) + 2
            u, v = round(uv[0]), round(uv[1])
            window = towel_ab[
                max(v - reach, 0) : max(v + reach + 1, 0), max(u - reach, 0) : max(u + reach + 1, 0)
            ].reshape(-1, 2)
            window = window[np.isfinite(window[:, 0])].astype(np.float64)
            near = bool(
                len(window)
                and np.min(np.linalg.norm(window - ab, axis=1)) <= CORNER_VISIBLE_WITHIN_M
            )
        result.append(
            CornerTruth(
                name=name,
                towel_ab=(float(ab[0]), float(ab[1])),
                position_in_base=(float(position[0]), float(position[1]), float(position[2])),
                pixel=pixel,
                visible=bool(near),
            )
        )
    return tuple(result)


def project_point(
    point_in_base: FloatArray, camera_in_base: HomogeneousMatrix, intrinsics: CameraIntrinsics
) -> tuple[float, float]:
    uv = intrinsics.project(transform_points(invert_pose(camera_in_base), point_in_base))[0]
    return (float(uv[0]), float(uv[1]))
