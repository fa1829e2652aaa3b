"""Edge evidence from 3D: the silhouette, and steps between layers inside it.

A layer lying on another is a few millimetres nearer the camera, about the
sensor's own noise at 1.5 m. The gradient of the lightly smoothed depth,
less the surface's own slope (a median over about 20 px, which a thin step
does not move), peaks on the steps and nowhere beside them; what one pixel
cannot show, the mean along a line can: lines.py and anchored.py verify
every inner edge that way.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.params import PerceptionParams
from unfold_towel.perception.segmentation import BoolImage, Segmentation

Image = npt.NDArray[np.float32]

INNER_MARGIN_PX = 4
"""Steps are not looked for this close to the silhouette, where the smoothing is one-sided."""
TENSOR_SIZE_PX = 5
RIDGE_NOISE_FACTOR = 2.6
"""Ridge pixels weaker than this many noise sigmas do not vote."""
NOISE_SUBSAMPLE = 3
"""Every third row and column of the inside is plenty for the noise's median."""
MIN_BLUR_WEIGHT = 0.3
"""Deep inside a dropout the smoothed depth is a guess: no step is looked for there."""
SLOPE_CELL_PX = 4
"""The slope is taken on cells of 4x4 pixels, 5x5 cells at a time."""


@dataclass(frozen=True)
class Evidence:
    origin: tuple[int, int]
    """(u, v) of the region of interest's top-left pixel in the frame."""
    points: FloatArray
    """(n, 2) evidence pixels (u, v) in frame coordinates."""
    normal_angle: FloatArray
    """(n,) direction of each pixel's edge normal, radians in [0, pi)."""
    weight: FloatArray
    """(n,) Hough vote of each pixel."""
    silhouette: npt.NDArray[np.bool_]
    """(n,) whether the pixel lies on the silhouette rather than on an inner step."""
    step_gradient: tuple[Image, Image]
    """ROI images of the step filter's gradient (mm per pixel), for verifying inner edges."""
    step_noise: float
    """Sigma of one gradient component where there is no step, mm per pixel."""
    inner: BoolImage
    """ROI pixels where steps were looked for."""
    scan: Image
    """(h, w, 3) gradient u, gradient v and inside, stacked for the anchored ray scans."""


def gather_evidence(
    depth_m: npt.NDArray[np.float32], segmentation: Segmentation, params: PerceptionParams
) -> Evidence:
    mask = segmentation.mask
    roi = segmentation.box
    v0, u0 = roi[0].start, roi[1].start
    m = mask[roi]
    m8 = m.astype(np.uint8)
    depth = depth_m[roi]

    # Silhouette: border pixels of the mask that nothing in front of the towel hides.
    kernel3 = np.ones((3, 3), np.uint8)
    border = m & ~(cv2.erode(m8, kernel3, borderType=cv2.BORDER_REPLICATE) > 0)
    hidden = cv2.dilate(segmentation.hidden_by[roi].astype(np.uint8), np.ones((7, 7), np.uint8))
    border &= hidden == 0
    border[[0, -1], :] = False
    border[:, [0, -1]] = False
    soft = cv2.GaussianBlur(m.astype(np.float32), (0, 0), 1.5)
    sx = cv2.Sobel(soft, cv2.CV_32F, 1, 0, ksize=3)
    sy = cv2.Sobel(soft, cv2.CV_32F, 0, 1, ksize=3)
    bv, bu = np.nonzero(border)
    border_angle = np.mod(np.arctan2(sy[bv, bu], sx[bv, bu]), np.pi)

    # Inner steps: the gradient of the smoothed depth less the surface's own slope.
    seen = m & (depth > 0)  # the towel's mask spans dropouts that have no depth
    weight = seen.astype(np.float32)
    d_mm = np.where(seen, depth, 0.0).astype(np.float32) * np.float32(1000.0)  # 0 elsewhere
    fine, supported = _normalized_blur(d_mm, weight, params.inner_scale_px)
    gx = cv2.Sobel(fine, cv2.CV_32F, 1, 0, ksize=3) * np.float32(0.125)
    gy = cv2.Sobel(fine, cv2.CV_32F, 0, 1, ksize=3) * np.float32(0.125)
    slope = _slope(gx, gy, weight)
    gx -= slope[..., 0]
    gy -= slope[..., 1]
    inner_size = 2 * INNER_MARGIN_PX + 1
    inner = cv2.erode(m8, np.ones((inner_size, inner_size), np.uint8)) > 0
    inner &= cv2.erode(supported.astype(np.uint8), kernel3) > 0
    # Nor in the fingers' reach, where the cut below the gripper biases the smoothing.
    gu, gv = segmentation.grasp_pixel[0] - u0, segmentation.grasp_pixel[1] - v0
    cv2.circle(inner.view(np.uint8), (round(gu), round(gv)), int(params.grasp_zone_px), 0, -1)
    magnitude: Image = np.asarray(cv2.magnitude(gx, gy), dtype=np.float32)
    inside = magnitude[::NOISE_SUBSAMPLE, ::NOISE_SUBSAMPLE][
        inner[::NOISE_SUBSAMPLE, ::NOISE_SUBSAMPLE]
    ]
    # The median of a 2-D Gaussian vector's length is 1.177 sigma; steps are too few to matter.
    noise = float(np.median(inside)) / 1.177 if inside.size else 1.0
    ridge = _non_max(magnitude, gx, gy, inner & (magnitude > RIDGE_NOISE_FACTOR * noise))
    iv, iu = np.nonzero(ridge)
    # One pixel's gradient direction is as noisy as the step is weak; the structure
    # tensor averages the direction along the edge.
    box = (TENSOR_SIZE_PX, TENSOR_SIZE_PX)
    jxx = cv2.boxFilter(gx * gx, -1, box)[iv, iu]
    jxy = cv2.boxFilter(gx * gy, -1, box)[iv, iu]
    jyy = cv2.boxFilter(gy * gy, -1, box)[iv, iu]
    inner_angle = np.mod(0.5 * np.arctan2(2.0 * jxy, jxx - jyy), np.pi)
    inner_weight = np.minimum(magnitude[iv, iu] / (4.0 * noise), 1.0)

    points = np.concatenate([np.stack([bu, bv], axis=1), np.stack([iu, iv], axis=1)]).astype(
        np.float64
    ) + np.array([u0, v0], dtype=np.float64)
    return Evidence(
        origin=(u0, v0),
        points=points,
        normal_angle=np.concatenate([border_angle, inner_angle]).astype(np.float64),
        weight=np.concatenate([np.ones(len(bu)), inner_weight]).astype(np.float64),
        silhouette=np.concatenate([np.ones(len(bu), bool), np.zeros(len(iu), bool)]),
        step_gradient=(gx, gy),
        step_noise=noise,
        inner=inner,
        scan=np.asarray(cv2.merge([gx, gy, inner.astype(np.float32)]), dtype=np.float32),
    )


def _normalized_blur(weighted: Image, weight: Image, sigma: float) -> tuple[Image, BoolImage]:
    """Gaussian smoothing that ignores pixels of zero weight instead of pulling towards 0,
    and where enough weight was near for the result to mean anything.

    ``weighted`` holds the values already multiplied by their weight.
    """
    num = cv2.GaussianBlur(weighted, (0, 0), sigma)
    den = cv2.GaussianBlur(weight, (0, 0), sigma)
    result: Image = num / np.maximum(den, np.float32(1e-3))
    return result, den >= MIN_BLUR_WEIGHT


def _slope(gx: Image, gy: Image, weight: Image) -> Image:
    """The surface's own slope under the steps: a median of the gradient over about 20 px,
    as (h, w, 2) for u and v.

    A median, unlike a Gaussian, ignores the thin band of a step, so no echo of
    a strong step appears beside it.
    """
    h, w = gx.shape
    size = (max(w // SLOPE_CELL_PX, 1), max(h // SLOPE_CELL_PX, 1))
    stacked = cv2.merge([gx * weight, gy * weight, weight])
    cells = cv2.resize(stacked, size, interpolation=cv2.INTER_AREA)
    share = cells[..., 2:]
    cells[..., :2] = np.where(share > 0.5, cells[..., :2] / np.maximum(share, 1e-3), 0.0)
    median = cv2.medianBlur(cells.astype(np.float32), 5)[..., :2]
    result: Image = np.asarray(
        cv2.resize(median, (w, h), interpolation=cv2.INTER_LINEAR), dtype=np.float32
    )
    return result


def _non_max(magnitude: Image, gx: Image, gy: Image, candidate: BoolImage) -> BoolImage:
    """Canny's thinning, on the candidate pixels only: keep a pixel if no neighbour across
    the edge is stronger."""
    v, u = np.nonzero(candidate)
    angle = np.mod(np.arctan2(gy[v, u], gx[v, u]), np.pi)
    sector = (np.round(angle / (np.pi / 4)).astype(np.int64)) % 4
    du = np.array([1, 1, 0, -1])[sector]
    dv = np.array([0, 1, 1, 1])[sector]
    h, w = magnitude.shape
    here = magnitude[v, u]
    ahead = magnitude[np.clip(v + dv, 0, h - 1), np.clip(u + du, 0, w - 1)]
    behind = magnitude[np.clip(v - dv, 0, h - 1), np.clip(u - du, 0, w - 1)]
    keep = np.zeros(magnitude.shape, dtype=bool)
    keep[v[(here >= ahead) & (here > behind)], u[(here >= ahead) & (here > behind)]] = True
    return keep
