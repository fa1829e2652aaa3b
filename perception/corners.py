"""Where a corner of the cloth shows in the frame, read off the depth alone.

The seed paper finds a neighbouring corner through the layers and their
mapping onto the unfolded towel. On cloth that drapes, curls and bunches (the
simulated physics frames) the edges and junctions that mapping needs are lost
far more often than the corners themselves: a corner still shows as a convex
vertex of a patch of surface bounded by the silhouette or by a step in depth,
on the near side of that step. This module lists such vertices and orders them
by what a towel corner looks like. A towel's outline bends at folds as sharply
as at its corners, but a fold's vertex seldom lies over another layer: a
square vertex with farther cloth just beyond it, a tip over a layer, is the
likeliest corner. And a towel hung from a corner holds its neighbours a side's
length from the grasp point, about 1/sqrt(2) of the way to the opposite
corner (the lowest point), while folds near the bottom lie almost as far as
the lowest point itself. Both readings were found on development physics
seeds 200-339; ``bench topology`` counts each group's corners
(``corner_groups``) and scores the first (``corner_in_view``).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.segmentation import BoolImage, Segmentation

STEP_M = 0.015
"""A depth step between neighbouring pixels larger than this parts two patches."""
MIN_PATCH_M = 0.03
"""Patches smaller than this square are noise or a sliver along a step."""
OUTLINE_TOLERANCE_M = 0.015
"""How far the polygon of a patch may leave its outline: smaller wrinkles are ignored."""
MAX_ANGLE_DEG = 150.0
RIGHT_ANGLE_DEG = 95.0
"""Seen from in front, a towel's corner opens a little past square (the cloth leans)."""
RIGHT_ANGLE_TOLERANCE_DEG = 15.0
GRIPPER_CLEARANCE_M = 0.06
"""Points closer than this to the grasp point would have gripper B collide with A: no
corner in view here, and no grasp target in topology either."""
OPPOSITE_CLEARANCE_M = 0.08
"""Points this close to the lowest point are the opposite corner, not a neighbour."""
BORDER_PX = 8
"""Points this near the image border may belong to cloth cut off by it."""
OUTSIDE_PX = 6
INSIDE_PX = 3
SIDE_OVER_DIAGONAL = 1.0 / np.sqrt(2.0)
"""A square towel's side over its diagonal: where its neighbouring corners hang, as a
fraction of the distance from the grasp point to the opposite corner."""
SQUARE_OVER_CLOTH, SQUARE_OVER_BACKGROUND, NOT_SQUARE = (
    "square_over_cloth",
    "square_over_background",
    "not_square",
)
GROUPS = (SQUARE_OVER_CLOTH, SQUARE_OVER_BACKGROUND, NOT_SQUARE)
"""The likeliest corners first: a tip over a layer, then other square vertices."""


@dataclass(frozen=True)
class CornerCandidate:
    pixel: tuple[float, float]
    point_camera_m: tuple[float, float, float]
    angle_deg: float
    """The patch's inner angle at the vertex, in the image."""
    from_lowest_m: float
    """Distance in the image from the lowest towel point, at the towel's median depth."""
    over_cloth: bool
    """Beyond the vertex lies cloth farther away, not background: a tip over a layer."""
    reach: float
    """Distance from the grasp point over the lowest point's, in 3D."""

    @property
    def square(self) -> bool:
        return abs(self.angle_deg - RIGHT_ANGLE_DEG) <= RIGHT_ANGLE_TOLERANCE_DEG

    @property
    def group(self) -> str:
        """One of GROUPS, the likeliest corners first."""
        if not self.square:
            return NOT_SQUARE
        return SQUARE_OVER_CLOTH if self.over_cloth else SQUARE_OVER_BACKGROUND

    def rank(self) -> tuple[int, float]:
        """By group, then by how near a side's length from the grasp point it lies."""
        return GROUPS.index(self.group), abs(self.reach - SIDE_OVER_DIAGONAL)


def corner_candidates(frame: DepthFrame, segmentation: Segmentation) -> list[CornerCandidate]:
    """Convex, occluding vertices of the towel's smooth patches, most corner-like first
    (``CornerCandidate.rank``)."""
    mask = segmentation.mask
    depth = frame.depth_m.astype(np.float64)
    seen = mask & (depth > 0)
    if not seen.any():
        return []
    px_per_m = frame.intrinsics.fx_in_pixels / float(np.median(depth[seen]))
    grasp = np.asarray(segmentation.grasp_pixel, dtype=np.float64)
    lowest = _lowest_pixel(seen, segmentation.down_in_image)
    lowest_point = _point_at(frame, lowest, seen)
    held = np.asarray(segmentation.grasp_point_camera_m, dtype=np.float64)
    hang = None if lowest_point is None else float(np.linalg.norm(lowest_point - held))
    found: list[CornerCandidate] = []
    for patch in _patches(depth, seen, px_per_m):
        for pixel, angle in _convex_vertices(patch, px_per_m):
            if (
                np.linalg.norm(pixel - grasp) < GRIPPER_CLEARANCE_M * px_per_m
                or np.linalg.norm(pixel - lowest) < OPPOSITE_CLEARANCE_M * px_per_m
            ):
                continue
            beyond = _beyond(pixel, angle[1], depth, seen)
            if beyond is None:
                continue
            point = _point_at(frame, pixel, patch)
            if point is None:
                continue
            reach = float(np.linalg.norm(point - held)) / hang if hang else SIDE_OVER_DIAGONAL
            found.append(
                CornerCandidate(
                    pixel=(float(pixel[0]), float(pixel[1])),
                    point_camera_m=(float(point[0]), float(point[1]), float(point[2])),
                    angle_deg=float(angle[0]),
                    from_lowest_m=float(np.linalg.norm(pixel - lowest) / px_per_m),
                    over_cloth=beyond == "cloth",
                    reach=reach,
                )
            )
    found.sort(key=CornerCandidate.rank)
    return found


def _lowest_pixel(seen: BoolImage, down: FloatArray) -> FloatArray:
    v, u = np.nonzero(seen)
    k = int(np.argmax(u * down[0] + v * down[1]))
    return np.array([u[k], v[k]], dtype=np.float64)


def _patches(depth: np.ndarray, seen: BoolImage, px_per_m: float) -> list[BoolImage]:
    """The towel cut along its depth steps into smooth, connected patches."""
    surface = np.where(seen, depth, np.nan)
    with np.errstate(invalid="ignore"):
        across = np.abs(np.diff(surface, axis=1)) > STEP_M
        down = np.abs(np.diff(surface, axis=0)) > STEP_M
    step = np.zeros_like(seen)
    step[:, 1:] |= across
    step[:, :-1] |= across
    step[1:] |= down
    step[:-1] |= down
    count, labels = cv2.connectedComponents((seen & ~step).astype(np.uint8), connectivity=4)
    smallest = (MIN_PATCH_M * px_per_m) ** 2
    patches = [labels == k for k in range(1, count)]
    return [p for p in patches if p.sum() >= smallest]


def _convex_vertices(
    patch: BoolImage, px_per_m: float
) -> list[tuple[FloatArray, tuple[float, FloatArray]]]:
    """(pixel, (inner angle in degrees, outward unit bisector)) per convex vertex."""
    contours, _ = cv2.findContours(patch.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    outline = max(contours, key=cv2.contourArea).astype(np.float32)
    polygon = cv2.approxPolyDP(outline, OUTLINE_TOLERANCE_M * px_per_m, True)[:, 0, :]
    polygon = polygon.astype(np.float64)
    if len(polygon) < 3:
        return []
    before, after = np.roll(polygon, 1, axis=0), np.roll(polygon, -1, axis=0)
    back, ahead = before - polygon, after - polygon
    back /= np.linalg.norm(back, axis=1, keepdims=True) + 1e-12
    ahead /= np.linalg.norm(ahead, axis=1, keepdims=True) + 1e-12
    cosine = np.clip(np.sum(back * ahead, axis=1), -1.0, 1.0)
    d1, d2 = polygon - before, after - polygon
    turn = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    orientation = np.sum(before[:, 0] * polygon[:, 1] - polygon[:, 0] * before[:, 1])
    out = []
    for k in range(len(polygon)):
        angle = float(np.degrees(np.arccos(cosine[k])))
        if np.sign(turn[k]) != np.sign(orientation) or angle > MAX_ANGLE_DEG:
            continue
        bisector = -(back[k] + ahead[k])
        bisector /= np.linalg.norm(bisector) + 1e-12
        out.append((polygon[k], (angle, bisector)))
    return out


def _beyond(
    pixel: FloatArray, outward: FloatArray, depth: np.ndarray, seen: BoolImage
) -> str | None:
    """What lies beyond the vertex where the patch ends there ("background" or farther
    "cloth"); None where a nearer layer lying over it cuts the patch off, or the image
    border is too close to tell."""
    height, width = seen.shape
    out = np.round(pixel + OUTSIDE_PX * outward).astype(int)
    inside = np.round(pixel - INSIDE_PX * outward).astype(int)
    for u, v in (out, inside):
        if not (BORDER_PX <= u < width - BORDER_PX and BORDER_PX <= v < height - BORDER_PX):
            return None
    if not seen[out[1], out[0]]:
        return "background"
    near = depth[inside[1], inside[0]]
    return "cloth" if near > 0 and depth[out[1], out[0]] > near + 0.7 * STEP_M else None


def _point_at(frame: DepthFrame, pixel: FloatArray, patch: BoolImage) -> FloatArray | None:
    """The 3D point of the vertex: the median of the patch's depths just inside it."""
    u, v = round(float(pixel[0])), round(float(pixel[1]))
    window = (slice(max(v - 3, 0), v + 4), slice(max(u - 3, 0), u + 4))
    values = frame.depth_m[window][patch[window]]
    values = values[values > 0]
    if not len(values):
        return None
    depth = float(np.median(values))
    point: FloatArray = frame.intrinsics.deproject(np.array([pixel]), [depth])[0]
    return point
