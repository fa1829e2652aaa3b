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
import numpy.typing as npt
from unfold_towel.geometry import FloatArray, point_segment_distance
from unfold_towel.perception.evidence import Evidence
from unfold_towel.perception.lines import (
    CORRELATION_PX,
    Segment,
    mean_step,
    principal_direction,
)
from unfold_towel.perception.params import PerceptionParams

RAY_STEP_DEG = 1.0
SAMPLE_PX = 2.0
MAX_REACH_PX = 320.0
ANCHOR_Z = 8.0
"""Sigmas a ray's step must reach: about 10^5 rays and lengths are tried per anchor, but
they are correlated (neighbouring rays and lengths share most samples), and every ray
kept must then lie along its ridge pixels (MIN_SUPPORT) and pass the segment's own test."""
SAME_ANCHOR_PX = 8.0
"""A ray from this close to the start of a known edge, along it, is that edge again."""
DISTINCT_ANCHOR_PX = 2.0
"""Anchors closer than this are one. Two ends a few pixels apart are both tried: rays are
a degree apart, and a short border seen from 3 px beside its end loses its step."""
REFINE_BAND_PX = 3.0
REFIT_WIDTH_PX = 1.5
MIN_REFINE_POINTS = 6
KEEP_ANCHOR_PX = 4.0
"""A refit keeps the anchor as its start when it passes this close to it."""
REFIT_KEEP = 0.8
"""A refit replaces the ray when it keeps this much of the ray's length."""
MIN_SUPPORT = 0.5
"""Share of a ray's searched length with a ridge pixel on it: less is a ray across the grain."""
KNOWN_ANGLE_DEG = 10.0
NEAR_KNOWN_PX = 4.0
"""A ray within this angle and distance of a known edge is that edge, unless it is longer
than ABSORB_FRACTION of the ray: then the ray joins that edge's pieces."""
ABSORB_FRACTION = 0.8
OVERSHOOT_MIN_PX = 6.0
"""A ray's stretch past a known edge along it this long must show that edge's step."""
OVERSHOOT_SHARE = 0.5
"""Of the known edge's mean step, what a stretch of the same edge shows at least."""
ECHO_ANGLE_DEG = 20.0
ECHO_PX = 5.0
"""A ray mostly this close to a longer edge at a small angle follows it, then leaves it."""
TIP_SLACK_PX = 4.0
MAX_BRIDGE_PX = 80.0
BRIDGE_SEEN_PX = 20.0
"""A bridge the step search sees less of than this needs no ridge pixels on it: a short
border beside the silhouette lies mostly where steps are not looked for, and the few
pixels it has there are smoothed one-sided; its mean step alone must pass."""
CORNER_MIN_DEG = 20.0
MAX_TURN_DEG = 8.0
"""A refit turning a bridge by more than this follows other ridge pixels: a short border
beside the silhouette has few of its own."""
CORNER_REACH_PX = 22.0
"""Silhouette segments whose ends stop this short of each other meet at a corner."""


def anchored_segments(
    evidence: Evidence,
    anchors: FloatArray,
    known: list[Segment],
    params: PerceptionParams,
    min_inside_px: float,
) -> list[Segment]:
    """Rays from each anchor that cross at least ``min_inside_px`` of the step search area
    with a step well above the noise."""
    stacked = evidence.scan  # one resampling per anchor for all three
    origin = np.array(evidence.origin, dtype=float)
    rays = round(360.0 / RAY_STEP_DEG)
    angles = np.radians(np.arange(rays) * RAY_STEP_DEG)
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    nx = (-directions[:, 1:]).astype(np.float32)
    ny = directions[:, :1].astype(np.float32)
    h, w = stacked.shape[:2]
    box_corners = np.array([[0.0, 0.0], [w, 0.0], [0.0, h], [w, h]])
    per_sample = np.float32(SAMPLE_PX / CORRELATION_PX)
    noise = np.float32(evidence.step_noise)
    min_count = min_inside_px / SAMPLE_PX
    found: list[Segment] = []
    for anchor in _distinct(anchors):
        # Rays as rows of a polar resampling: row i is the ray at i degrees from +u.
        centre = (float(anchor[0] - origin[0]), float(anchor[1] - origin[1]))
        # As far as the towel's box reaches from here, no farther.
        reach = min(float(np.max(np.linalg.norm(box_corners - centre, axis=1))), MAX_REACH_PX)
        samples = max(int(reach / SAMPLE_PX), 2)
        t = (np.arange(samples) + 0.5) * (reach / samples)
        polar = cv2.warpPolar(
            stacked, (samples, rays), centre, reach, cv2.INTER_NEAREST | cv2.WARP_FILL_OUTLIERS
        )
        inside = polar[..., 2] > 0.5
        # Only rays that cross enough of the towel's inside are summed, and only as far
        # as any of them is still inside.
        rows = np.flatnonzero(inside.sum(axis=1) >= min_count)
        if not len(rows):
            continue
        inside = inside[rows]
        last = int(np.flatnonzero(inside.any(axis=0))[-1]) + 1
        inside = inside[:, :last]
        sub_polar = polar[rows, :last]
        across = sub_polar[..., 0] * nx[rows] + sub_polar[..., 1] * ny[rows]
        across[~inside] = 0.0
        total = np.cumsum(across, axis=1)
        count = np.cumsum(inside, axis=1, dtype=np.float32)
        # z of the mean step over each prefix of each ray; either sign of step.
        z = np.abs(total) / np.sqrt(np.maximum(count, 1.0))
        z *= np.sqrt(per_sample) / noise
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


def bridges(
    evidence: Evidence,
    segments: list[Segment],
    corners: FloatArray,
    params: PerceptionParams,
) -> list[Segment]:
    """Short borders from a corner of the silhouette to the end of an inner edge.

    A flap's tip is where two of its borders meet; when one was found, the other
    runs from that tip to a corner where the fold meets the outline. Such a
    border is often short and beside the silhouette, where a ray from the corner
    sees too little of it to stand out among all the rays; tested as the one
    segment it must be, its mean step needs only the usual bound.
    """
    found: list[Segment] = []
    for segment in [s for s in segments if not s.silhouette]:
        for tip in (segment.start, segment.end):
            for corner in corners:
                length = max(float(np.linalg.norm(corner - tip)), 1e-9)
                if not (params.min_edge_px <= length <= MAX_BRIDGE_PX):
                    continue
                d = (corner - tip) / length
                if abs(float(d @ segment.direction)) > np.cos(np.radians(ECHO_ANGLE_DEG)):
                    continue  # along the edge itself
                if any(_joins(s, tip, corner) for s in segments + found if s is not segment):
                    continue
                bridge = _bridge(evidence, tip, corner, params)
                if bridge is not None:
                    found.append(bridge)
    return found


def _bridge(
    evidence: Evidence, tip: FloatArray, corner: FloatArray, params: PerceptionParams
) -> Segment | None:
    """The border from tip to corner, refitted to its ridge pixels when they follow it
    better: a tip and a corner each lie a few pixels off where the border really ends."""
    start, end, support = tip, corner, _support(evidence, tip, corner)
    length = max(float(np.linalg.norm(corner - tip)), 1e-9)
    refined = _refine(evidence, tip, corner)
    if refined is not None:
        # The ridge pixels stop short of a corner on the silhouette, where steps are not
        # looked for: the refitted line is carried on to the corner when it passes by it.
        r_start, r_end, _ = refined
        d = (r_end - r_start) / max(float(np.linalg.norm(r_end - r_start)), 1e-9)
        offset = corner - r_start
        turn = np.degrees(np.arccos(min(abs(float(d @ (corner - tip))) / length, 1.0)))
        if abs(float(offset @ np.array([-d[1], d[0]]))) <= KEEP_ANCHOR_PX and turn <= MAX_TURN_DEG:
            r_end = r_start + d * float(offset @ d)
            r_support = _support(evidence, r_start, r_end)
            if r_support > support:
                start, end, support = r_start, r_end, r_support
    if support < MIN_SUPPORT and _inner_samples(evidence, start, end) >= BRIDGE_SEEN_PX:
        return None
    return _verified(evidence, start, end, params, support)


def _joins(s: Segment, a: FloatArray, b: FloatArray) -> bool:
    """Whether s already runs from near a to near b."""
    near = CORNER_REACH_PX
    return bool(
        (np.linalg.norm(s.start - a) <= near and np.linalg.norm(s.end - b) <= near)
        or (np.linalg.norm(s.start - b) <= near and np.linalg.norm(s.end - a) <= near)
    )


def interior_ends(segments: list[Segment], params: PerceptionParams) -> list[FloatArray]:
    """Ends of inner segments away from the silhouette: a flap's tip, where a border too
    short or weak to be found from elsewhere may start."""
    reach = params.junction_radius_px + TIP_SLACK_PX
    silhouette = [s for s in segments if s.silhouette]
    return [
        end
        for segment in segments
        if not segment.silhouette
        for end in (segment.start, segment.end)
        if all(point_segment_distance(end, other.start, other.end) > reach for other in silhouette)
    ]


def _verified(
    evidence: Evidence,
    start: FloatArray,
    end: FloatArray,
    params: PerceptionParams,
    support: float,
) -> Segment | None:
    """A segment whose mean step stands clear of the noise for its length, upper end first."""
    length = float(np.linalg.norm(end - start))
    step, side = mean_step(evidence, start, end)
    samples = max(length / CORRELATION_PX, 1.0)
    bound = max(params.step_snr * evidence.step_noise / np.sqrt(samples), params.min_step_mm_per_px)
    if step < bound:
        return None
    d = end - start
    if d[1] < 0 or (d[1] == 0 and d[0] < 0):
        start, end, side = end, start, -side
    return Segment(start.copy(), end.copy(), False, support, step / bound, side)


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
    samples = start + np.arange(0.0, length, 1.0)[:, None] * d
    pieces: list[Segment] = []
    for other in known:
        od = other.direction
        if (other.silhouette or other.length >= length) and abs(float(d @ od)) >= np.cos(
            np.radians(ECHO_ANGLE_DEG)
        ):
            # Mostly alongside a longer edge, at a small angle: the ray follows that edge
            # for a while, then leaves it.
            beside = np.abs((samples - other.start) @ np.array([-od[1], od[0]]))
            along = (samples - other.start) @ od
            close = (beside <= ECHO_PX) & (along >= 0.0) & (along <= other.length)
            if close.mean() >= 0.5:
                return None
        if abs(float(d @ od)) < np.cos(np.radians(KNOWN_ANGLE_DEG)):
            continue
        if not other.silhouette and other.length < ABSORB_FRACTION * length:
            pieces.append(other)
            continue  # a piece of this edge: the ray joins the pieces, assembly drops them
        n = np.array([-od[1], od[0]])
        mid = start + d * length / 2
        if abs(float((mid - other.start) @ n)) <= NEAR_KNOWN_PX:
            return None
        if point_segment_distance(start, other.start, other.end) <= SAME_ANCHOR_PX:
            return None  # from the start of a known edge, along it: that edge again
    # The ray refitted to its ridge pixels when that follows them better: the anchor can
    # be a few pixels off the edge's start, and rays are a degree apart.
    support = _support(evidence, start, end)
    refined = _refine(evidence, start, end)
    if refined is not None:
        r_start, r_end, r_support = refined
        r_length = float(np.linalg.norm(r_end - r_start))
        if r_support >= support and r_length >= max(REFIT_KEEP * length, params.min_edge_px):
            start, end, support = r_start, r_end, r_support
    if support < MIN_SUPPORT:
        return None  # a ray across the grain of the ridge pixels, not along an edge
    if any(_overshoots(evidence, start, end, piece) for piece in pieces):
        return None
    return _verified(evidence, start, end, params, support)


def _overshoots(evidence: Evidence, start: FloatArray, end: FloatArray, piece: Segment) -> bool:
    """Whether the segment runs on past a known edge along it where that edge's step is not.

    A ray from a flap's tip along another flap's border passes between the
    two tips, then on along the border: most of its length lies on the border,
    so its mean step passes, and it would replace the border with a longer one
    that joins the tips. Its stretch off the border shows a fraction of the
    border's step, what the tips' own borders lend it; a stretch of the same
    edge shows about as much. A gap in the evidence (a dropout) refutes nothing.
    """
    d = end - start
    length = float(np.linalg.norm(d))
    d = d / max(length, 1e-9)
    n = np.array([-d[1], d[0]])
    if max(abs(float((p - start) @ n)) for p in (piece.start, piece.end)) > NEAR_KNOWN_PX:
        return False
    lo, hi = sorted(float((p - start) @ d) for p in (piece.start, piece.end))
    step, side = mean_step(evidence, piece.start, piece.end)
    if float((piece.end - piece.start) @ d) < 0:
        side = -side
    for a, b in ((0.0, lo), (hi, length)):
        p, q = start + a * d, start + b * d
        if b - a < OVERSHOOT_MIN_PX or _inner_samples(evidence, p, q) < OVERSHOOT_MIN_PX:
            continue
        stretch, stretch_side = mean_step(evidence, p, q)
        if stretch < OVERSHOOT_SHARE * step or stretch_side != side:
            return True
    return False


def _inner_samples(evidence: Evidence, start: FloatArray, end: FloatArray) -> int:
    """Pixels along the segment where steps were looked for."""
    length = float(np.linalg.norm(end - start))
    s = np.arange(0.0, length, 1.0)
    d = (end - start) / max(length, 1e-9)
    p = np.round(start + s[:, None] * d - np.array(evidence.origin)).astype(np.int64)
    h, w = evidence.inner.shape
    seen = (p[:, 0] >= 0) & (p[:, 0] < w) & (p[:, 1] >= 0) & (p[:, 1] < h)
    return int(evidence.inner[p[seen, 1], p[seen, 0]].sum())


def _support(evidence: Evidence, start: FloatArray, end: FloatArray) -> float:
    """Fraction of a segment's length inside the step search area with an inner ridge
    pixel right on it (a border close beside the silhouette is partly outside it)."""
    d = end - start
    length = float(np.linalg.norm(d))
    d = d / max(length, 1e-9)
    rel = evidence.points[~evidence.silhouette] - start
    along = rel @ d
    on = (
        (np.abs(rel @ np.array([-d[1], d[0]])) <= REFIT_WIDTH_PX) & (along >= 0) & (along <= length)
    )
    covered = np.unique(np.round(along[on]).astype(np.int64)).size
    return min(covered / max(_inner_samples(evidence, start, end), 1), 1.0)


def _refine(
    evidence: Evidence, start: FloatArray, end: FloatArray
) -> tuple[FloatArray, FloatArray, float] | None:
    """The ray refitted to the ridge pixels near it: the anchor end is kept where the fit
    passes close to it; the far end is where the ridge pixels stop."""
    inner = ~evidence.silhouette
    d = (end - start) / max(float(np.linalg.norm(end - start)), 1e-9)
    n = np.array([-d[1], d[0]])
    rel = evidence.points - start
    along = rel @ d
    length = float(np.linalg.norm(end - start))
    near = inner & (np.abs(rel @ n) <= REFINE_BAND_PX) & (along >= -2.0) & (along <= length + 2.0)
    pts = evidence.points[near]
    if len(pts) < MIN_REFINE_POINTS:
        return None
    mean = pts.mean(axis=0)
    fd = principal_direction(pts - mean)
    if fd @ d < 0:
        fd = -fd
    fn = np.array([-fd[1], fd[0]])
    close = np.abs((pts - mean) @ fn) <= REFIT_WIDTH_PX
    pts = pts[close]
    if len(pts) < MIN_REFINE_POINTS:
        return None
    t = (pts - mean) @ fd
    t_anchor = float((start - mean) @ fd)
    lo = t_anchor if abs(float((start - mean) @ fn)) <= KEEP_ANCHOR_PX else float(t.min())
    hi = float(t.max())
    if hi - lo < 1.0:
        return None
    covered = np.unique(np.round(t[(t >= lo) & (t <= hi)]).astype(np.int64)).size
    return mean + fd * lo, mean + fd * hi, min(covered / (hi - lo), 1.0)


def _peaks(values: npt.NDArray[np.floating], floor: float) -> list[int]:
    """Rays whose score is the largest within 3 degrees either side and above the floor."""
    n = len(values)
    peaks = []
    for i in np.flatnonzero(values >= floor):
        window = values[(np.arange(i - 3, i + 4)) % n]
        if values[i] >= window.max():
            peaks.append(int(i))
    return peaks


def silhouette_corners(segments: list[Segment]) -> list[FloatArray]:
    """Where silhouette segments that stop short of each other would meet.

    The sensor loses pixels at sharp corners, so segment ends lie a few pixels
    inside them; a flap's border starts at the corner itself.
    """
    sil = [s for s in segments if s.silhouette]
    corners: list[FloatArray] = []
    for i, a in enumerate(sil):
        for b in sil[i + 1 :]:
            if abs(float(a.direction @ b.direction)) > np.cos(np.radians(CORNER_MIN_DEG)):
                continue
            ends = [(p, q) for p in (a.start, a.end) for q in (b.start, b.end)]
            p, q = min(ends, key=lambda e: float(np.linalg.norm(e[0] - e[1])))
            if np.linalg.norm(p - q) > CORNER_REACH_PX:
                continue
            # Intersection of the two lines.
            m = np.array([a.direction, -b.direction]).T
            s, _ = np.linalg.solve(m, b.start - a.start)
            x = a.start + s * a.direction
            if max(np.linalg.norm(x - p), np.linalg.norm(x - q)) <= CORNER_REACH_PX:
                corners.append(x)
    return corners


def _distinct(points: FloatArray) -> list[FloatArray]:
    kept: list[FloatArray] = []
    for p in points:
        if all(np.linalg.norm(p - q) > DISTINCT_ANCHOR_PX for q in kept):
            kept.append(p)
    return kept
