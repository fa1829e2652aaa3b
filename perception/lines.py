"""Straight edge segments out of scattered evidence pixels: an oriented Hough transform.

Each pixel votes only for lines near its own edge direction, so a long weak
edge outvotes the noise around it; the strongest line is taken, its supported
runs are fitted and their pixels removed, and the votes are updated until no
line has enough support. Inner runs must then show a step whose mean along
the line stands clear of the noise, which is where the paper's detector lost
edges and invented others.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.evidence import Evidence
from unfold_towel.perception.params import PerceptionParams

THETA_BINS = 120
"""1.5 degree bins of the line normal over [0, pi)."""
RHO_BIN_PX = 2.0
VOTE_SPREAD_BINS = 2
"""A pixel votes for normals within this many bins of its own."""
LINE_WIDTH_PX = 2.0
CLAIM_BAND_PX = 6.0
"""Points this close to a Hough line are all that its fit and claim can touch."""
"""Evidence within this of a line supports it."""
ANGLE_SUPPORT_DEG = 15.0
SILHOUETTE_ANGLE_SUPPORT_DEG = 8.0
"""The silhouette's normals come from the clean mask, so they can be held tighter."""
INNER_MIN_FACTOR = 1.5
REFIT_WIDTH_PX = 1.5
REFITS = 2
MAX_LINES = 40
MIN_VOTES = 12.0
MAX_MISSES = 3
"""Peaks in a row that give no segment before the search stops: past the edges, only noise."""
CORRELATION_PX = 3.0
"""Step-gradient samples closer than this along a line are not independent."""


@dataclass(frozen=True)
class Segment:
    start: FloatArray
    end: FloatArray
    silhouette: bool
    support: float
    """Fraction of the segment's length with evidence."""
    strength: float
    """Silhouette: 1. Inner: mean step gradient along the line over the noise bound."""
    near_side: int
    """For inner steps, +1 if the nearer layer lies left of start->end in the image, else -1."""

    @property
    def direction(self) -> FloatArray:
        d = self.end - self.start
        result: FloatArray = d / max(float(np.linalg.norm(d)), 1e-9)
        return result

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.end - self.start))


def extract_segments(evidence: Evidence, params: PerceptionParams) -> list[Segment]:
    points = evidence.points
    n = len(points)
    if n == 0:
        return []
    centre = points.mean(axis=0)
    xy = points - centre
    thetas = (np.arange(THETA_BINS) + 0.5) * (np.pi / THETA_BINS)
    cos_t, sin_t = np.cos(thetas), np.sin(thetas)
    max_rho = float(np.abs(xy).sum(axis=1).max()) + 2 * RHO_BIN_PX
    rho_bins = int(np.ceil(2 * max_rho / RHO_BIN_PX)) + 1
    own_bin = np.floor(evidence.normal_angle / (np.pi / THETA_BINS)).astype(np.int64)
    spread = np.arange(-VOTE_SPREAD_BINS, VOTE_SPREAD_BINS + 1)
    theta_index = (own_bin[:, None] + spread[None]) % THETA_BINS
    rho = xy[:, :1] * cos_t[theta_index] + xy[:, 1:] * sin_t[theta_index]
    # Normals near 0 and near pi are the same line with rho negated.
    wrapped = (own_bin[:, None] + spread[None]) != theta_index
    rho = np.where(wrapped, -rho, rho)
    rho_index = np.clip(np.round((rho + max_rho) / RHO_BIN_PX).astype(np.int64), 0, rho_bins - 1)
    cells = theta_index * rho_bins + rho_index
    weights = np.repeat(evidence.weight[:, None], len(spread), axis=1)
    size = THETA_BINS * rho_bins
    votes = np.bincount(cells.ravel(), weights.ravel(), minlength=size)
    alive = np.ones(n, dtype=bool)
    segments: list[Segment] = []
    misses = 0
    for _ in range(MAX_LINES):
        if misses >= MAX_MISSES:
            break
        # Peaks of the votes summed over 3x3 cells: a line's votes straddle bin borders.
        pooled = cv2.boxFilter(
            votes.reshape(THETA_BINS, rho_bins),
            -1,
            (3, 3),
            normalize=False,
            borderType=cv2.BORDER_CONSTANT,
        )
        peak = int(np.argmax(pooled))
        if pooled.flat[peak] < MIN_VOTES:
            break
        theta = thetas[peak // rho_bins]
        line_rho = (peak % rho_bins) * RHO_BIN_PX - max_rho
        normal = np.array([np.cos(theta), np.sin(theta)])
        found, used = _segments_on_line(evidence, xy, centre, alive, normal, line_rho, params)
        misses = 0 if found else misses + 1
        # This line is done: silence its cells, so that the points it left alone (they
        # belong to other edges) can still vote for those.
        t_i, r_i = peak // rho_bins, peak % rho_bins
        for dt in range(-2, 3):
            row = ((t_i + dt) % THETA_BINS) * rho_bins
            votes[row + max(r_i - 2, 0) : row + min(r_i + 3, rho_bins)] = 0.0
        segments.extend(found)
        alive &= ~used
        gone = np.flatnonzero(used)
        votes -= np.bincount(cells[gone].ravel(), weights[gone].ravel(), minlength=size)
    return segments


def _segments_on_line(
    evidence: Evidence,
    xy: FloatArray,
    centre: FloatArray,
    alive: np.ndarray,
    normal: FloatArray,
    rho: float,
    params: PerceptionParams,
) -> tuple[list[Segment], np.ndarray]:
    """The supported runs along one Hough line, refitted, and the pixels they claim."""
    used = np.zeros(len(xy), dtype=bool)
    # Everything below works on a band around the line: a few hundred of thousands of points.
    band = np.flatnonzero(alive & (np.abs(xy @ normal - rho) <= CLAIM_BAND_PX))
    theta = float(np.arctan2(normal[1], normal[0])) % np.pi
    diff = np.abs(evidence.normal_angle[band] - theta)
    tolerance = np.where(
        evidence.silhouette[band],
        np.radians(SILHOUETTE_ANGLE_SUPPORT_DEG),
        np.radians(ANGLE_SUPPORT_DEG),
    )
    compatible = np.minimum(diff, np.pi - diff) <= tolerance
    near_band = compatible & (np.abs(xy[band] @ normal - rho) <= LINE_WIDTH_PX + 1.0)
    index = band[near_band]
    if len(index) < 4:
        return [], used
    near = np.zeros(len(xy), dtype=bool)
    near[index] = True
    direction = np.array([-normal[1], normal[0]])
    t = xy[index] @ direction
    order = np.argsort(t)
    index, t = index[order], t[order]
    breaks = np.flatnonzero(np.diff(t) > params.max_gap_px) + 1
    segments: list[Segment] = []
    for run in np.split(np.arange(len(index)), breaks):
        members = index[run]
        if t[run[-1]] - t[run[0]] < params.min_edge_px or len(members) < 6:
            continue
        segment = _fit(evidence, xy, centre, members, index, params)
        if segment is not None:
            segments.append(segment)
            # Claim what else lies on the fitted segment, so no twin line is found.
            d = segment.direction
            n2 = np.array([-d[1], d[0]])
            rel = xy[band] - (segment.start - centre)
            along = rel @ d
            claim = (
                (np.abs(rel @ n2) <= LINE_WIDTH_PX + 0.5)
                & (along >= -2.0)
                & (along <= segment.length + 2.0)
            )
            used[band[claim]] = True
    return segments, used


def _fit(
    evidence: Evidence,
    xy: FloatArray,
    centre: FloatArray,
    members: np.ndarray,
    pool: np.ndarray,
    params: PerceptionParams,
) -> Segment | None:
    """Total least squares through the run, refitted on what lies close to the fit.

    Near a corner the Hough band also holds the neighbouring edge's pixels, which
    would tilt a single fit. Inner runs must then show a step above the noise.
    """
    pts = xy[members]
    mean = pts.mean(axis=0)
    d = principal_direction(pts - mean)
    t = (pts - mean) @ d
    lo, hi = float(t.min()) - 1.0, float(t.max()) + 1.0
    for _ in range(REFITS):
        rel = xy[pool] - mean
        along = rel @ d
        across = rel @ np.array([-d[1], d[0]])
        chosen = pool[(np.abs(across) <= REFIT_WIDTH_PX) & (along >= lo) & (along <= hi)]
        if len(chosen) < 6:
            return None
        members, pts = chosen, xy[chosen]
        new_mean = pts.mean(axis=0)
        lo, hi = lo + float((mean - new_mean) @ d), hi + float((mean - new_mean) @ d)
        mean = new_mean
        d = principal_direction(pts - mean)
    if d[1] < 0 or (d[1] == 0 and d[0] < 0):
        d = -d  # start at the upper end
    t = (pts - mean) @ d
    start = mean + d * t.min() + centre
    end = mean + d * t.max() + centre
    length = float(t.max() - t.min())
    if length < params.min_edge_px:
        return None
    silhouette = bool(evidence.silhouette[members].mean() >= 0.5)
    covered = np.unique(np.round(t).astype(np.int64)).size
    support = min(covered / max(length, 1.0), 1.0)
    if silhouette:
        if support < 0.5:
            return None
        return Segment(start, end, True, support, 1.0, 0)
    if length < INNER_MIN_FACTOR * params.min_edge_px:
        return None  # short inner runs are where noise most often lines up
    step, side = mean_step(evidence, start, end)
    samples = max(length / CORRELATION_PX, 1.0)
    bound = max(params.step_snr * evidence.step_noise / np.sqrt(samples), params.min_step_mm_per_px)
    if step < bound:
        return None
    return Segment(start, end, False, support, step / bound, side)


def principal_direction(centred: FloatArray) -> FloatArray:
    """The total-least-squares direction of centred points, from their 2x2 scatter."""
    sxx = float(centred[:, 0] @ centred[:, 0])
    syy = float(centred[:, 1] @ centred[:, 1])
    sxy = float(centred[:, 0] @ centred[:, 1])
    angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    return np.array([np.cos(angle), np.sin(angle)])


def mean_step(evidence: Evidence, start: FloatArray, end: FloatArray) -> tuple[float, int]:
    """Mean step gradient across the segment, at the best of three offsets for the whole line.

    One offset for the line, not one per sample: a per-sample maximum would lift
    pure noise to a mean well above zero.
    """
    gx, gy = evidence.step_gradient
    h, w = gx.shape
    d = end - start
    length = float(np.linalg.norm(d))
    d = d / max(length, 1e-9)
    normal = np.array([-d[1], d[0]])  # left of start->end in the image (v down)
    s = np.linspace(0.0, length, max(int(length), 2))
    base = start[None] + s[:, None] * d - np.array(evidence.origin, dtype=float)
    best = 0.0
    for offset in (-1.0, 0.0, 1.0):
        p = base + offset * normal
        u = np.clip(np.round(p[:, 0]).astype(int), 0, w - 1)
        v = np.clip(np.round(p[:, 1]).astype(int), 0, h - 1)
        inside = evidence.inner[v, u]
        if not inside.any():
            continue
        across = float(np.mean(gx[v, u][inside] * normal[0] + gy[v, u][inside] * normal[1]))
        if abs(across) > abs(best):
            best = across
    # Depth grows away from the camera: a positive gradient along the normal means the
    # nearer layer lies on the other side.
    return abs(best), (-1 if best >= 0 else 1)
