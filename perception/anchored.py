"""Weak layer steps found from where they must start.

A flap folded over from near the grasp point, or a corner flopped over lower
down, has borders that start at the grasp point or at a corner of the
silhouette. From each such anchor, the step gradient is summed along rays
every degree; a ray whose running sum stands well above the noise is an
edge, however weak each pixel of it. This catches the 4 mm steps that the
Hough search misses when their pixels' directions wander.
"""

from __future__ import annotations

import cv2
import numpy as np
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.evidence import Evidence
from unfold_towel.perception.lines import CORRELATION_PX, Segment
from unfold_towel.perception.params import PerceptionParams

RAY_STEP_DEG = 1.0
SAMPLE_PX = 2.0
MAX_REACH_PX = 320.0
ANCHOR_Z = 8.0
"""Sigmas a ray's step must reach: about 10^5 rays and lengths are tried per anchor."""
SAME_ANCHOR_PX = 8.0
NEAR_KNOWN_PX = 4.0


def anchored_segments(
    evidence: Evidence,
    anchors: FloatArray,
    known: list[Segment],
    params: PerceptionParams,
) -> list[Segment]:
    gx, gy = evidence.step_gradient
    # One resampling per anchor for all three: gradient u, gradient v, inside.
    stacked = cv2.merge([gx, gy, evidence.inner.astype(np.float32)])
    origin = np.array(evidence.origin, dtype=float)
    rays = int(round(360.0 / RAY_STEP_DEG))
    angles = np.radians(np.arange(rays) * RAY_STEP_DEG)
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    nx = (-directions[:, 1:]).astype(np.float32)
    ny = directions[:, :1].astype(np.float32)
    samples = int(MAX_REACH_PX / SAMPLE_PX)
    t = (np.arange(samples) + 0.5) * SAMPLE_PX
    per_sample = np.float32(SAMPLE_PX / CORRELATION_PX)
    noise = np.float32(evidence.step_noise)
    min_count = 1.5 * params.min_edge_px / SAMPLE_PX
    found: list[Segment] = []
    for anchor in _distinct(anchors):
        # Rays as rows of a polar resampling: row i is the ray at i degrees from +u.
        centre = (float(anchor[0] - origin[0]), float(anchor[1] - origin[1]))

        polar = cv2.warpPolar(
            stacked, (samples, rays), centre, MAX_REACH_PX,
            cv2.INTER_NEAREST | cv2.WARP_FILL_OUTLIERS,
        )
        inside = polar[..., 2] > 0.5
        # Only rays that cross enough of the towel's inside are summed.
        rows = np.flatnonzero(inside.sum(axis=1) >= min_count)
        if not len(rows):
            continue
        inside = inside[rows]
        across = polar[rows, :, 0] * nx[rows] + polar[rows, :, 1] * ny[rows]
        total = np.cumsum(np.where(inside, across, np.float32(0.0)), axis=1)
        count = np.cumsum(inside, axis=1, dtype=np.float32)
        # z of the mean step over each prefix of each ray; either sign of step.
        z = np.abs(total) * np.sqrt(per_sample) / (noise * np.sqrt(np.maximum(count, 1.0)))
        z[count < min_count] = 0.0
        best_len = np.argmax(z, axis=1)
        best_z = np.zeros(rays, dtype=np.float32)
        best_z[rows] = z[np.arange(len(rows)), best_len]
        ray_len = np.zeros(rays, dtype=np.int64)
        ray_len[rows] = best_len
        for ray in _peaks(best_z, ANCHOR_Z):
            length = t[ray_len[ray]]
            start, end = anchor, anchor + directions[ray] * length
            segment = _as_segment(evidence, start, end, known + found, params)
            if segment is not None:
                found.append(segment)
    return found


def _as_segment(
    evidence: Evidence,
    start: FloatArray,
    end: FloatArray,
    known: list[Segment],
    params: PerceptionParams,
) -> Segment | None:
    """The ray's stretch that lies on the towel's inside, unless a known edge holds it."""
    d = end - start
    length = float(np.linalg.norm(d))
    d = d / length
    for other in known:
        od = other.direction
        if abs(float(d @ od)) < np.cos(np.radians(8.0)):
            continue
        n = np.array([-od[1], od[0]])
        mid = start + d * length / 2
        if abs(float((mid - other.start) @ n)) <= NEAR_KNOWN_PX:
            return None
    from unfold_towel.perception.lines import _mean_step

    step, side = _mean_step(evidence, start, end)
    samples = max(length / CORRELATION_PX, 1.0)
    bound = max(params.step_snr * evidence.step_noise / np.sqrt(samples), params.min_step_mm_per_px)
    if step < bound:
        return None
    if d[1] < 0 or (d[1] == 0 and d[0] < 0):
        start, end, side = end, start, -side
    return Segment(start.copy(), end.copy(), False, 1.0, step / bound, side)


def _peaks(values: FloatArray, floor: float) -> list[int]:
    """Rays whose score is the largest within 3 degrees either side and above the floor."""
    n = len(values)
    peaks = []
    for i in np.flatnonzero(values >= floor):
        window = values[(np.arange(i - 3, i + 4)) % n]
        if values[i] >= window.max():
            peaks.append(int(i))
    return peaks


def _distinct(points: FloatArray) -> list[FloatArray]:
    kept: list[FloatArray] = []
    for p in points:
        if all(np.linalg.norm(p - q) > SAME_ANCHOR_PX for q in kept):
            kept.append(p)
    return kept
