"""From segments to the paper's edges and junctions (Section II-A, last steps).

Segments are classed by their angle to gravity in the image, cleaned of
spurious short twins, snapped to the edges they run into, merged when one
continues another of its class across a gap, and met at junctions: two lower
ends, two upper ends, or an end on another edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from unfold_towel.geometry import FloatArray, point_polyline_distance, point_segment_distance
from unfold_towel.perception.features import EdgeClass
from unfold_towel.perception.lines import Segment
from unfold_towel.perception.params import PerceptionParams

TWIN_DISTANCE_PX = 8.0
"""A shorter segment this close to a longer parallel one is its echo, not an edge: the
step filter answers a strong step with a weak one of opposite sign about 5 px beside it."""
TWIN_DEG = 10.0
"""An echo runs parallel to its edge; a flap's short border leaving a side at 15 degrees
from the corner they share is no echo, though its far end lies as close."""
SNAP_REACH_PX = 14.0
"""An end is carried this far along its edge to meet the edge it runs into."""
PARALLEL_DEG = 20.0
SHALLOW_DEG = 5.0
CORNER_REACH_PX = 22.0
OVERLAP_FRACTION = 0.8
ISOLATED_MIN_FACTOR = 4.0
COLLINEAR_PX = 4.0
SNAP_BESIDE_PX = 9.0
"""An end this close beside another edge may be carried on to meet it at a shallow angle."""
FOLD_RAY_PX = 400.0
RUN_ON_FACTOR = 2.0
"""A silhouette edge's top this many grasp-zone rims from the grasp point may run on to it
(1.5 to 3 gave the same frames on the development seeds)."""


@dataclass(eq=False)
class Chain:
    """An edge under construction: a polyline, upper end first."""

    points: list[FloatArray]
    silhouette: bool
    support: float
    strength: float
    near_side: int
    edge_class: EdgeClass = EdgeClass.VERTICAL
    reaches_grasp: bool = False
    fold: bool = False

    @property
    def upper(self) -> FloatArray:
        return self.points[0]

    @property
    def lower(self) -> FloatArray:
        return self.points[-1]

    @property
    def direction(self) -> FloatArray:
        d = self.lower - self.upper
        result: FloatArray = d / max(math.hypot(float(d[0]), float(d[1])), 1e-9)
        return result

    @property
    def length(self) -> float:
        pts = np.array(self.points)
        return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


@dataclass(frozen=True)
class JunctionDraft:
    pixel: FloatArray
    edges: tuple[int, ...]


def classify(direction: FloatArray, down: FloatArray, tolerance_deg: float) -> EdgeClass:
    """The paper's four classes, from the angle between an edge and the image's down."""
    cross = down[0] * direction[1] - down[1] * direction[0]
    angle = np.degrees(np.arctan2(cross, float(direction @ down)))
    if angle > 90.0:
        angle -= 180.0
    elif angle < -90.0:
        angle += 180.0
    if abs(angle) <= tolerance_deg:
        return EdgeClass.VERTICAL
    if abs(angle) >= 90.0 - tolerance_deg:
        return EdgeClass.HORIZONTAL
    # Positive: turning from down towards the image's -u, i.e. down and to the left.
    return EdgeClass.LEFT if angle > 0 else EdgeClass.RIGHT


def assemble(
    segments: list[Segment],
    down: FloatArray,
    grasp_pixel: FloatArray,
    image_size: tuple[int, int],
    params: PerceptionParams,
) -> tuple[list[Chain], list[JunctionDraft]]:
    chains = [_chain(s, down) for s in _connected(segments, params)]
    chains = _drop_twins(chains)
    _snap_ends(chains, grasp_pixel, params.grasp_zone_px)
    chains = _merge(chains, down, params)
    for chain in chains:
        chain.points = _simplify(chain.points, params.douglas_peucker_px)
        chain.edge_class = classify(chain.direction, down, params.class_tolerance_deg)
    chains = [c for c in chains if c.length >= params.min_edge_px]
    junctions = _kept_junctions(chains, grasp_pixel, image_size, params)
    _extend_to_grasp(chains, junctions, grasp_pixel, params)
    _mark_folds(chains)
    if _split_folds(chains, junctions, params):
        junctions = _kept_junctions(chains, grasp_pixel, image_size, params)
        _extend_to_grasp(chains, junctions, grasp_pixel, params)
    return chains, junctions


def _kept_junctions(
    chains: list[Chain],
    grasp_pixel: FloatArray,
    image_size: tuple[int, int],
    params: PerceptionParams,
) -> list[JunctionDraft]:
    width, height = image_size
    r = params.junction_radius_px
    return [
        j
        for j in _junctions(chains, r, grasp_pixel, params)
        # Edges meeting at the grasp point meet at the gripper: that point is known apart.
        if float(np.linalg.norm(j.pixel - grasp_pixel)) > params.grasp_zone_px
        # Edges cut by the image's border end there, whether or not they meet beyond it.
        and r <= j.pixel[0] <= width - 1 - r
        and r <= j.pixel[1] <= height - 1 - r
    ]


def _connected(segments: list[Segment], params: PerceptionParams) -> list[Segment]:
    """Drop short inner segments that touch nothing at either end.

    A layer's border runs from junction to junction; a short step floating in
    the middle of a layer is noise that lined up, the more likely as the search
    tries every line in the frame.
    """
    reach = params.junction_radius_px + SNAP_REACH_PX
    kept = []
    for s in segments:
        if not s.silhouette and s.length < ISOLATED_MIN_FACTOR * params.min_edge_px:
            touching = any(
                other is not s
                and (
                    min(point_segment_distance(p, other.start, other.end) for p in (s.start, s.end))
                    <= reach
                    or _in_line(s, other)  # a piece of an edge split by a dropout
                )
                for other in segments
            )
            if not touching:
                continue
        kept.append(s)
    return kept


def _in_line(a: Segment, b: Segment) -> bool:
    """Whether b lies on a's line, at a's angle, within the collinearity tolerance."""
    if _angle_deg(a.direction, b.direction) > PARALLEL_DEG / 2:
        return False
    n = np.array([-a.direction[1], a.direction[0]])
    return max(abs(float((p - a.start) @ n)) for p in (b.start, b.end)) <= COLLINEAR_PX


def _chain(segment: Segment, down: FloatArray) -> Chain:
    start, end, side = segment.start, segment.end, segment.near_side
    if (end - start) @ down < 0:
        start, end, side = end, start, -side
    return Chain(
        [start.copy(), end.copy()],
        segment.silhouette,
        segment.support,
        segment.strength,
        side,
    )


def _drop_twins(chains: list[Chain]) -> list[Chain]:
    """The paper's 'small spurious edge next to a big one': drop the echo."""
    order = sorted(range(len(chains)), key=lambda i: -chains[i].length)
    kept: list[Chain] = []
    for i in order:
        c = chains[i]
        echo = False
        for big in kept:
            if _angle_deg(c.direction, big.direction) > TWIN_DEG:
                continue
            far = max(point_segment_distance(p, big.upper, big.lower) for p in (c.upper, c.lower))
            if far <= TWIN_DISTANCE_PX:
                echo = True
                break
        if not echo:
            kept.append(c)
    return kept


def _snap_ends(chains: list[Chain], grasp_pixel: FloatArray, grasp_zone_px: float) -> None:
    """Carry each end to where its line meets the edge it runs into, if that is close.

    Close means within a few pixels along the edge, or, for an end lying beside
    another edge and meeting it at a shallow angle, as far as the lines take to
    cross: steps are not looked for right beside the silhouette, so folds that
    reach it at a shallow angle near the held corner stop short of it. No end is
    carried past the grasp point, into the fingers. Every end is carried against
    the edges as found, then all at once: two ends that stop short of the same
    corner both reach it, whichever is taken first.
    """
    moves: list[tuple[Chain, int, FloatArray]] = []
    for c in chains:
        others = [o for o in chains if o is not c]
        if not others:
            continue
        # Every other edge at once: its ends, direction and length.
        upper = np.array([o.upper for o in others])
        lower = np.array([o.lower for o in others])
        span = lower - upper
        length = np.maximum(np.linalg.norm(span, axis=1), 1e-9)
        both_silhouette = np.array([c.silhouette and o.silhouette for o in others])
        direction = c.direction
        cos = np.abs(span @ direction) / length
        angle = np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))
        for which in (0, -1):
            end = c.points[which]
            outward = -direction if which == 0 else direction
            rel = upper - end
            t_seg = np.clip(-(rel * span).sum(axis=1) / length**2, 0.0, 1.0)
            beside = np.linalg.norm(rel + t_seg[:, None] * span, axis=1)
            # Two silhouette edges that stop short of each other lost their corner to
            # the sensor's dropout there.
            reach = np.where(both_silhouette, CORNER_REACH_PX, SNAP_REACH_PX)
            shallow = (angle < PARALLEL_DEG + 20.0) & (beside <= SNAP_BESIDE_PX)
            with np.errstate(divide="ignore"):
                carried = beside / np.sin(np.radians(np.maximum(angle, 1e-3))) + 2.0
            reach = np.where(shallow, np.maximum(reach, carried), reach)
            usable = (angle >= SHALLOW_DEG) & (shallow | (angle >= PARALLEL_DEG))
            # Where the line end + t * outward crosses each segment (extended by the reach).
            denom = outward[0] * span[:, 1] - outward[1] * span[:, 0]
            usable &= np.abs(denom) > 1e-9
            denom = np.where(usable, denom, 1.0)
            along = (rel[:, 0] * span[:, 1] - rel[:, 1] * span[:, 0]) / denom
            s = (rel[:, 0] * outward[1] - rel[:, 1] * outward[0]) / denom
            pad = SNAP_REACH_PX / length
            usable &= (s >= -pad) & (s <= 1 + pad) & (np.abs(along) <= reach)
            points = end + along[:, None] * outward
            # Back as far as forward: two edges overlapping at a shallow angle are cut where
            # their lines cross; but never past the grasp point, into the fingers.
            to_grasp = points - grasp_pixel
            usable &= ~(
                (np.linalg.norm(to_grasp, axis=1) <= grasp_zone_px) & (to_grasp @ direction < 0)
            )
            if usable.any():
                k = int(np.argmin(np.where(usable, np.abs(along), np.inf)))
                moves.append((c, which, points[k]))
    for c, which, point in moves:
        c.points[which] = point


def _merge(chains: list[Chain], down: FloatArray, params: PerceptionParams) -> list[Chain]:
    """Join an edge to one that continues it below, across a gap or overlapping it.

    The paper merges same-class edges whose ends meet; here the test is the
    angle between them, so an edge near a class border is not split by it.
    """
    chains = sorted(chains, key=lambda c: float(c.upper @ down))
    merged = True
    while merged:
        merged = False
        for a in chains:
            for b in chains:
                if a is b or not _continues(a, b, chains, params):
                    continue
                overlap = float((a.lower - b.upper) @ a.direction)
                if overlap <= 0.0:
                    a.points = a.points + b.points
                elif float((b.lower - a.lower) @ a.direction) > 0.0:
                    # Two fits of one edge that overlap: one straight edge over both.
                    a.points = [a.upper, b.lower]
                a.support = (a.support * a.length + b.support * b.length) / (a.length + b.length)
                a.strength = min(a.strength, b.strength)
                a.silhouette = a.silhouette and b.silhouette
                chains.remove(b)
                merged = True
                break
            if merged:
                break
    return chains


def _continues(a: Chain, b: Chain, chains: list[Chain], params: PerceptionParams) -> bool:
    if a.silhouette != b.silhouette:
        return False
    direction = a.direction
    if _angle_deg(direction, b.direction) > params.merge_angle_deg:
        return False  # first, as it rules out nearly every pair
    gap = float(np.linalg.norm(b.upper - a.lower))
    ahead = float((b.upper - a.lower) @ direction)
    if ahead >= 0.0 and gap > params.merge_gap_px:
        return False
    if ahead < 0.0 and -ahead > OVERLAP_FRACTION * min(a.length, b.length):
        return False  # not a continuation: one lies alongside the other
    if float((b.upper - a.upper) @ direction) < 0.0:
        return False
    # Collinear: the shorter one's ends near the longer one's line (a short piece's own
    # direction, carried along a long one, drifts by more than the tolerance).
    long, short = (a, b) if a.length >= b.length else (b, a)
    d = long.direction
    normal = np.array([-d[1], d[0]])
    if max(abs((p - long.upper) @ normal) for p in (short.upper, short.lower)) > COLLINEAR_PX:
        return False
    # Not across another edge: then the gap is that edge's layer hiding this one.
    for other in chains:
        if other is a or other is b:
            continue
        if _segments_cross(a.lower, b.upper, other.upper, other.lower, margin=3.0):
            return False
    return True


def _junctions(
    chains: list[Chain], radius: float, grasp_pixel: FloatArray, params: PerceptionParams
) -> list[JunctionDraft]:
    """The paper's rules: ends near ends (corners) and ends near another edge (T).

    An inner edge's upper end at the rim of the grasp zone, pointing at the grasp
    point, ends there because steps are not looked for inside the zone: it meets
    the others at the grasp point, not where it stops.
    """
    candidates: list[tuple[FloatArray, set[int]]] = []
    polylines = [np.array(c.points) for c in chains]
    for i, c in enumerate(chains):
        ends = [c.lower] if _cut_by_grasp_zone(c, grasp_pixel, params) else [c.upper, c.lower]
        for end in ends:
            for j, polyline in enumerate(polylines):
                if j == i:
                    continue
                if point_polyline_distance(end, polyline) <= radius:
                    candidates.append((end, {i, j}))
    groups: list[tuple[list[FloatArray], set[int]]] = []
    for point, members in candidates:
        for points, edges in groups:
            if np.linalg.norm(np.mean(points, axis=0) - point) <= radius:
                points.append(point)
                edges |= members
                break
        else:
            groups.append(([point], set(members)))
    return [
        JunctionDraft(np.mean(points, axis=0), tuple(sorted(edges))) for points, edges in groups
    ]


def _cut_by_grasp_zone(c: Chain, grasp_pixel: FloatArray, params: PerceptionParams) -> bool:
    """An inner edge that stops at the zone because steps are not searched inside it."""
    return not c.silhouette and _from_grasp(c, grasp_pixel, params)


def _from_grasp(c: Chain, grasp_pixel: FloatArray, params: PerceptionParams) -> bool:
    """The edge's top is at the grasp zone's rim and it points at the grasp point."""
    rim = params.grasp_zone_px + params.junction_radius_px
    if float(np.linalg.norm(c.upper - grasp_pixel)) > rim:
        return False
    normal = np.array([-c.direction[1], c.direction[0]])
    return abs(float((grasp_pixel - c.upper) @ normal)) <= params.extend_to_grasp_px


def _extend_to_grasp(
    chains: list[Chain],
    junctions: list[JunctionDraft],
    grasp_pixel: FloatArray,
    params: PerceptionParams,
) -> None:
    """Section II-B: a vertical edge whose top is hidden continues up to the grasp point.

    An edge of a towel hanging from a corner that runs near-vertical and points
    at the grasp point is a fold through it; its upper part is hidden when the
    edge's top ends on another edge or nowhere, rather than in a corner.
    """
    for i, c in enumerate(chains):
        if _from_grasp(c, grasp_pixel, params):
            c.reaches_grasp = True  # it stops at the zone's rim, pointing at the grasp point
            continue
        if c.edge_class is not EdgeClass.VERTICAL:
            continue
        if float(np.linalg.norm(c.upper - grasp_pixel)) <= params.junction_radius_px:
            c.reaches_grasp = True
            continue
        if (grasp_pixel - c.upper) @ c.direction >= 0:
            continue  # the grasp point is not above this edge
        normal = np.array([-c.direction[1], c.direction[0]])
        if abs((grasp_pixel - c.upper) @ normal) > params.extend_to_grasp_px:
            continue
        top_is_corner = any(
            i in j.edges
            and np.linalg.norm(j.pixel - c.upper) <= params.junction_radius_px
            and any(
                np.linalg.norm(j.pixel - chains[k].upper) <= params.junction_radius_px
                or np.linalg.norm(j.pixel - chains[k].lower) <= params.junction_radius_px
                for k in j.edges
                if k != i
            )
            for j in junctions
        )
        c.reaches_grasp = not top_is_corner or _silhouette_runs_on(c, chains, grasp_pixel, params)


def _silhouette_runs_on(
    c: Chain, chains: list[Chain], grasp_pixel: FloatArray, params: PerceptionParams
) -> bool:
    """A silhouette edge whose top, near the grasp point, is a corner of inner edges only:
    a flap's tip just below the fingers. The silhouette runs on from there, and nothing
    but this edge leads it to the grasp point."""
    if not c.silhouette:
        return False
    if float(np.linalg.norm(c.upper - grasp_pixel)) > RUN_ON_FACTOR * (
        params.grasp_zone_px + params.junction_radius_px
    ):
        return False
    r = params.junction_radius_px
    return not any(
        o is not c
        and o.silhouette
        and min(np.linalg.norm(o.upper - c.upper), np.linalg.norm(o.lower - c.upper)) <= r
        for o in chains
    )


def _mark_folds(chains: list[Chain]) -> None:
    """A silhouette edge is a fold when the layer inside it lies in front of the next one.

    A flap folded to the front is bounded by its fold line on the silhouette and
    by steps down to the layer behind; rays cast inwards from a fold line first
    cross such a step from its near side. A free outline sees either the
    silhouette across or a step from its far side.
    """
    if all(c.silhouette for c in chains):
        return
    for c in chains:
        if c.silhouette:
            c.fold = _fold_votes(c, chains) > 0


def _fold_votes(c: Chain, chains: list[Chain]) -> int:
    """Rays cast both ways from three points along c: +1 for each that first meets an
    inner step from its near side, -1 from its far side."""
    votes = 0
    for s in (0.25, 0.5, 0.75):
        p0, p1 = _point_at(c, s)
        d = (p1 - p0) / max(float(np.linalg.norm(p1 - p0)), 1e-9)
        origin = p0 + (p1 - p0) * 0.5
        for inward in (np.array([-d[1], d[0]]), np.array([d[1], -d[0]])):
            hit = _first_hit(origin + 2.0 * inward, inward, chains, c)
            if hit is None:
                continue
            other, hit_point = hit
            if other.silhouette:
                continue
            # Which side of the step the ray came from.
            od = other.direction
            left = np.array([-od[1], od[0]])
            came_from = 1 if (origin - hit_point) @ left > 0 else -1
            votes += 1 if came_from == other.near_side else -1
    return votes


def _split_folds(
    chains: list[Chain], junctions: list[JunctionDraft], params: PerceptionParams
) -> bool:
    """Cut a fold on the silhouette where a flap's border leaves it, when only one side
    of the cut is a fold.

    A flap folded to the front ends where its border meets the fold line; past
    that point the silhouette is the layer behind's own outline, often within a
    few degrees of the fold's line, so the two come out as one straight edge
    and that outline is taken for part of the fold. Rays from each piece say
    which piece the flap lies along.
    """
    r = params.junction_radius_px
    cuts: dict[int, tuple[Chain, Chain]] = {}
    for i, c in enumerate(chains):
        if not (c.silhouette and c.fold):
            continue
        others = [o for o in chains if o is not c]
        for j in junctions:
            if i not in j.edges or not _border_ends_at(chains, j, r):
                continue
            pieces = _cut_at(c, j.pixel, params.min_edge_px)
            if pieces is None:
                continue
            votes = [_fold_votes(p, [*others, *pieces]) for p in pieces]
            if (votes[0] > 0) != (votes[1] > 0):
                for piece, v in zip(pieces, votes, strict=True):
                    piece.fold = v > 0
                cuts[i] = pieces
                break  # one cut per fold: the flap ends at one of its ends
    chains[:] = [piece for i, c in enumerate(chains) for piece in cuts.get(i, (c,))]
    return bool(cuts)


def _border_ends_at(chains: list[Chain], j: JunctionDraft, radius: float) -> bool:
    """Whether an inner edge of the junction has an end at it."""
    return any(
        not chains[k].silhouette
        and min(
            np.linalg.norm(chains[k].upper - j.pixel), np.linalg.norm(chains[k].lower - j.pixel)
        )
        <= radius
        for k in j.edges
    )


def _cut_at(c: Chain, point: FloatArray, shortest: float) -> tuple[Chain, Chain] | None:
    """c in two at the point of it nearest to ``point``, when both pieces are long enough."""
    pts = np.array(c.points)
    lengths = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    best: tuple[float, int, FloatArray] | None = None
    for k in range(len(pts) - 1):
        ab = pts[k + 1] - pts[k]
        t = float(np.clip((point - pts[k]) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
        foot = pts[k] + t * ab
        distance = float(np.linalg.norm(point - foot))
        if best is None or distance < best[0]:
            best = (distance, k, foot)
    assert best is not None
    _, k, foot = best
    upper_length = float(lengths[:k].sum() + np.linalg.norm(foot - pts[k]))
    if min(upper_length, float(lengths.sum()) - upper_length) < shortest:
        return None
    upper = [*(p.copy() for p in c.points[: k + 1]), foot.copy()]
    lower = [foot.copy(), *(p.copy() for p in c.points[k + 1 :])]
    pieces = []
    for points in (upper, lower):
        piece = Chain(points, c.silhouette, c.support, c.strength, c.near_side, c.edge_class)
        piece.fold = c.fold
        pieces.append(piece)
    pieces[0].reaches_grasp = c.reaches_grasp
    return pieces[0], pieces[1]


def _point_at(c: Chain, s: float) -> tuple[FloatArray, FloatArray]:
    """The polyline piece at fraction s of the length."""
    pts = np.array(c.points)
    lengths = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    target = s * lengths.sum()
    k = int(np.searchsorted(np.cumsum(lengths), target))
    k = min(k, len(pts) - 2)
    return pts[k], pts[k + 1]


def _first_hit(
    origin: FloatArray, direction: FloatArray, chains: list[Chain], skip: Chain
) -> tuple[Chain, FloatArray] | None:
    best: tuple[float, Chain, FloatArray] | None = None
    for other in chains:
        if other is skip:
            continue
        pts = other.points
        for k in range(len(pts) - 1):
            hit = _ray_segment(origin, direction, pts[k], pts[k + 1], slack=0.0)
            if hit is None:
                continue
            reach, point = hit
            if 0.0 < reach <= FOLD_RAY_PX and (best is None or reach < best[0]):
                best = (reach, other, point)
    return None if best is None else (best[1], best[2])


def _ray_segment(
    origin: FloatArray, direction: FloatArray, a: FloatArray, b: FloatArray, slack: float
) -> tuple[float, FloatArray] | None:
    """Where the line origin + t*direction meets segment ab (extended by slack): (t, point).

    Plain float arithmetic: these run thousands of times per frame on 2-vectors.
    """
    ox, oy, dx, dy = float(origin[0]), float(origin[1]), float(direction[0]), float(direction[1])
    ax, ay = float(a[0]), float(a[1])
    abx, aby = float(b[0]) - ax, float(b[1]) - ay
    denom = dx * aby - dy * abx
    if abs(denom) < 1e-9:
        return None
    rx, ry = ax - ox, ay - oy
    t = (rx * aby - ry * abx) / denom
    s = (rx * dy - ry * dx) / denom
    pad = slack / max(math.hypot(abx, aby), 1e-9)
    if s < -pad or s > 1 + pad:
        return None
    return t, np.array([ox + t * dx, oy + t * dy])


def _segments_cross(
    p0: FloatArray, p1: FloatArray, a: FloatArray, b: FloatArray, margin: float
) -> bool:
    d = p1 - p0
    length = float(np.linalg.norm(d))
    if length < 1e-9:
        return False
    hit = _ray_segment(p0, d / length, a, b, slack=margin)
    return hit is not None and -margin <= hit[0] <= length + margin


def _simplify(points: list[FloatArray], epsilon: float) -> list[FloatArray]:
    if len(points) <= 2:
        return points
    curve = np.array(points, dtype=np.float32).reshape(-1, 1, 2)
    simple = cv2.approxPolyDP(curve, epsilon, closed=False).reshape(-1, 2)
    return [np.asarray(p, dtype=np.float64) for p in simple]


def _angle_deg(u: FloatArray, v: FloatArray) -> float:
    ux, uy, vx, vy = float(u[0]), float(u[1]), float(v[0]), float(v[1])
    cos = abs(ux * vx + uy * vy) / max(math.hypot(ux, uy) * math.hypot(vx, vy), 1e-12)
    return math.degrees(math.acos(min(cos, 1.0)))
