"""Where each layer lies on the unfolded towel: rules, indicators, enumeration (Section III).

The towel frame: origin at the held corner, x along the upper side (the
shorter side at the held corner), y along the left side (the longer one),
so the unfolded towel is [0, width] x [0, height] with width <= height and
the lowest point, the opposite corner, at (width, height).

The layer with the lowest point covers the diagonal and is fixed: its two
edges at the lowest point give the angle alpha between the diagonal and the
side to the image's right, and with the diagonal's length, the towel's size.
Which of those edges is the lower side is the paper's omega test. Every other
layer is placed one by one, as a plane-to-towel isometry:

- folding axis (rule): a layer sharing an edge with a placed layer, on the
  same side of it, is that layer folded over the edge: it is mirrored across
  the edge. Side by side across an edge, it continues the placed layer.
- otherwise the layer lies either as it hangs or mirrored about the diagonal
  (the paper's left or right of the diagonal), and indicators choose.

The paper's convexity rule becomes containment: a placed layer must lie in
the towel's rectangle. Beyond the paper, two placed layers must not overlap on
the unfolded towel (no point of a towel lies in two places); both are costs,
and a placement far outside the rectangle is pruned. Configurations are
enumerated depth first, cut as soon as a partial one cannot beat the ones
kept, and ranked by the indicators less the costs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from unfold_towel.geometry import (
    FloatArray,
    convex_intersection,
    point_segment_distance,
    polygon_area,
)
from unfold_towel.perception.features import EdgeKind, TowelFeatures
from unfold_towel.topology.graph import HIDDEN, FeatureGraph
from unfold_towel.topology.layers import Layer

SIDES = ("upper", "left", "right", "lower")
FOLD = "fold"
KEEP = 4
"""Configurations kept and reported: the winner and its runners-up..."""
KEEP_WITHIN = 4.0
"""... if they score within this of the winner."""
CHOICES = ("as_hung", "mirrored", "attached")
"""Placements the rules leave open, which the indicators choose between."""
SIDES_PER_LAYER = 2
MAX_EXPANDED = 64
"""Partial configurations looked at per reading of the diagonal layer: a bound on the
time a towel whose every layer is open to choice can take (reported, never hidden)."""
PRUNE_OUTSIDE = 0.12
"""A placement reaching this fraction of the diagonal outside the towel breaks convexity..."""
PRUNE_GROWTH = 0.35
"""... and so does one pushing its far sides out by this much."""
GROWTH_WEIGHT = 0.5
"""Growing the towel past the diagonal layer's reach costs less than crossing its sides:
a fold may have hidden the opposite corner."""
SQUARE_DEG = 10.0
"""Two outline edges meeting within this of square at the lowest point make it the
opposite corner."""
COST_WEIGHT = 20.0
"""Score per unit of cost (fractions of the diagonal outside, of the area overlapped)."""
OMEGA_SCALE_DEG = 3.0
"""Omega difference at which the angle test casts a full vote."""
SIZE_SCALE = 0.03
"""Difference of the sides, as a fraction of the diagonal, casting a full vote."""
SIDE_TOLERANCE = 0.05
"""An edge lies on a side when both its ends are this fraction of the diagonal from it."""
BORDER_FACTOR = 2.0
"""... this many times that for a border perception saw inside the silhouette, with a step
and no sign of a fold: a flap's free edge, so a side, unless the geometry is far off (a
flap placed by folding it back lands a few centimetres from where it lay)."""
SURE_FRACTION = 0.4
"""... and this fraction of that when perception took the edge for a fold."""
COVERS = 0.9
"""Share of the diagonal layer a flap must hide to cover it whole (Fig. 7.a), given that
feature positions are a few pixels off."""
NEIGHBOUR_PX = 6.0
NEIGHBOUR_DEG = 10.0
TIE = 1e-6
FINAL_VOTES = 3.0
"""Inclination, omega and the shorter upper side: one vote each at most."""
ALPHA_MIN_EDGE = 0.1
"""Edges shorter than this fraction of the diagonal do not vote on the sides' direction."""
ALPHA_AGREE_DEG = 4.0


@dataclass(frozen=True)
class Placement:
    layer: int
    to_towel: FloatArray
    """(2, 3) affine map from hang-plane to towel coordinates."""
    how: str
    """"diagonal", "folding_axis", "continues", "as_hung" or "mirrored"."""
    parent: int | None
    """The layer it is placed against (None for the diagonal layer)."""
    polygon: FloatArray = field(repr=False, compare=False)
    """The layer's outline in towel coordinates: every cost and label reads it, and a
    placement is costed against each one placed after it."""
    box: tuple[float, float, float, float] = field(repr=False, compare=False)
    """(min x, min y, max x, max y) of ``polygon``: most layer pairs lie apart, and
    comparing boxes settles them without clipping."""
    key: tuple[int, bytes] = field(repr=False, compare=False)
    """The layer and its map, exactly: the same placement recurs across partial
    configurations (as hung, mirrored, folded over the same parent)."""

    def apply(self, plane_xy: FloatArray) -> FloatArray:
        result: FloatArray = plane_xy @ self.to_towel[:, :2].T + self.to_towel[:, 2]
        return result


@dataclass(frozen=True)
class Configuration:
    placements: tuple[Placement, ...]
    """One per layer, in layer order."""
    size_m: tuple[float, float]
    """(width, height): the upper side and the left side."""
    upper_side: str
    """"right" or "left": where, seen from the camera, the upper side leaves the grasp point."""
    score: float
    cost: float
    indicators: dict[str, float] = field(default_factory=dict)
    link_labels: tuple[str, ...] = ()
    """Per graph link: a side or "fold" ("" for links in no layer, but for the border of a
    strip too thin to be one, which doubles its fold)."""

    def polygon_m(self, layer: int, plane: FloatArray, layers: tuple[Layer, ...]) -> FloatArray:
        return self.placements[layer].apply(plane[list(layers[layer].nodes)])


@dataclass(frozen=True)
class _Problem:
    graph: FeatureGraph
    layers: tuple[Layer, ...]
    plane: FloatArray
    """(n, 2) node positions in the hang plane."""
    diagonal: int
    order: tuple[int, ...]
    fold_edges: frozenset[int]
    border_edges: frozenset[int]
    diagonal_m: float
    corner_at_lowest: bool
    """Two outline edges meet square at the lowest point: it is the opposite corner, and
    the diagonal layer's reach is the towel's size."""
    expanded: list[int]
    """Partial configurations looked at so far, per reading of the diagonal layer."""
    closest: dict[tuple[int, int], tuple[float, int, int]] = field(default_factory=dict)
    """(layer, other) -> (length difference, own link, its link) of their collinear edges
    nearest in length: hanging-view geometry, the same in every configuration."""
    covering: dict[int, bool] = field(default_factory=dict)
    overlaps: dict[tuple[tuple[int, bytes], tuple[int, bytes]], float] = field(default_factory=dict)
    """Area two placements share on the towel, by their keys."""
    lengths: list[float] = field(default_factory=list)
    """Per graph link, its length in the hang plane."""
    strip_borders: tuple[tuple[tuple[int, ...], tuple[tuple[int, ...], ...]], ...] = ()
    """Outline edges whose every link doubles fold links between the same two junctions:
    (the edge's links, per link the fold links it doubles). Graph geometry, the same in
    every configuration; see _label_thin_strips."""


def _place(
    problem: _Problem, layer: int, to_towel: FloatArray, how: str, parent: int | None
) -> Placement:
    polygon = problem.plane[list(problem.layers[layer].nodes)] @ to_towel[:, :2].T
    polygon = polygon + to_towel[:, 2]
    low, high = polygon.min(axis=0), polygon.max(axis=0)
    box = (float(low[0]), float(low[1]), float(high[0]), float(high[1]))
    return Placement(layer, to_towel, how, parent, polygon, box, (layer, to_towel.tobytes()))


def enumerate_configurations(
    features: TowelFeatures,
    graph: FeatureGraph,
    layers: tuple[Layer, ...],
    plane: FloatArray,
    diagonal: int,
) -> tuple[list[Configuration], bool]:
    """Every consistent configuration worth keeping, best first (at most ``KEEP``), and
    whether the search went to its end rather than stopping at ``MAX_EXPANDED``."""
    lowest = layers[diagonal].lower
    from_grasp = [i for i, layer in enumerate(layers) if graph.grasp in layer.nodes]
    below = [i for i in range(len(layers)) if i not in from_grasp]
    by_height = sorted(range(len(layers)), key=lambda i: graph.heights_m[layers[i].lower])
    order = tuple(
        [diagonal]
        + [i for i in by_height if i in from_grasp and i != diagonal]
        + [i for i in by_height if i in below and i != diagonal]
    )
    problem = _Problem(
        graph=graph,
        layers=layers,
        plane=plane,
        diagonal=diagonal,
        order=order,
        fold_edges=frozenset(
            i for i, edge in enumerate(features.edges) if edge.kind is EdgeKind.FOLD
        ),
        border_edges=frozenset(
            i
            for i, edge in enumerate(features.edges)
            if edge.kind is EdgeKind.OUTLINE and not edge.silhouette
        ),
        diagonal_m=float(np.linalg.norm(plane[lowest] - plane[graph.grasp])),
        corner_at_lowest=_square_outline_corner(graph, layers[diagonal], features),
        expanded=[0],
    )
    problem = replace(problem, strip_borders=_strip_borders(problem))
    kept: list[Configuration] = []
    alpha = _alpha(problem)
    complete = True
    for upper_side in ("right", "left"):
        to_towel, size = _diagonal_map(problem, alpha, upper_side)
        start = _place(problem, diagonal, to_towel, "diagonal", None)
        problem.expanded[0] = 0
        _search(problem, _Partial(upper_side, alpha, size, {diagonal: start}), kept)
        complete &= problem.expanded[0] <= MAX_EXPANDED
    kept.sort(key=lambda c: -c.score)
    return kept, complete


def _alpha(problem: _Problem) -> float:
    """Angle (radians) between the image's down and the towel's side on the image's right.

    The towel's sides run along two square directions, and so do the outline
    edges of the diagonal layer: alpha is the direction, modulo 90 degrees, on
    which most of their length agrees (a vote, so that an edge perception took
    for outline but which is a fold does not tilt it), refined over the edges
    that agree. Hung flat, the diagonal is vertical and the two edges at the
    lowest point alone would give it (the paper's omega angles); the vote also
    holds when a fold has taken the lowest corner away.
    """
    graph, layer = problem.graph, problem.layers[problem.diagonal]
    angles, lengths = [], []
    for link_index in layer.links:
        link = graph.links[link_index]
        if link.edge == HIDDEN or link.edge in problem.fold_edges:
            continue
        vx, vy = problem.plane[link.lower] - problem.plane[link.upper]
        length = math.hypot(vx, vy)
        if length < ALPHA_MIN_EDGE * problem.diagonal_m:
            continue
        angles.append(math.degrees(math.atan2(vx, vy)) % 90.0)
        lengths.append(length)
    if not angles:  # nothing but folds: the paper's picture, the diagonal vertical
        return math.radians(45.0)
    a, w = np.array(angles), np.array(lengths)

    def residual(centre: float) -> FloatArray:
        d: FloatArray = (a - centre + 45.0) % 90.0 - 45.0
        return d

    support = [float(w[np.abs(residual(c)) <= ALPHA_AGREE_DEG].sum()) for c in a]
    centre = float(a[int(np.argmax(support))])
    inliers = np.abs(residual(centre)) <= ALPHA_AGREE_DEG
    alpha = centre + float(np.average(residual(centre)[inliers], weights=w[inliers]))
    return math.radians(float(np.clip(alpha % 90.0, 1.0, 89.0)))


def _diagonal_map(
    problem: _Problem, alpha: float, upper_side: str
) -> tuple[FloatArray, tuple[float, float]]:
    """The diagonal layer's map, and the towel's size: how far the layer reaches along
    each side from the held corner (to the lowest point, when it is the opposite corner)."""
    right = np.array([math.sin(alpha), math.cos(alpha)])
    left = np.array([-math.cos(alpha), math.sin(alpha)])
    upper, side = (right, left) if upper_side == "right" else (left, right)
    to_towel = np.zeros((2, 3))
    to_towel[0, :2], to_towel[1, :2] = upper, side
    corners = problem.plane[list(problem.layers[problem.diagonal].nodes)] @ to_towel[:, :2].T
    return to_towel, (float(corners[:, 0].max()), float(corners[:, 1].max()))


@dataclass(frozen=True)
class _Partial:
    """A configuration under construction: one reading of the diagonal layer, the layers
    placed so far, the towel's size they imply, and what they have cost and won."""

    upper_side: str
    alpha: float
    size: tuple[float, float]
    placed: dict[int, Placement]
    cost: float = 0.0
    votes: float = 0.0


def _search(problem: _Problem, partial: _Partial, kept: list[Configuration]) -> None:
    problem.expanded[0] += 1
    if problem.expanded[0] > MAX_EXPANDED and kept:
        return  # many layers the rules leave open: the best found so far stand
    placed = partial.placed
    remaining = [i for i in problem.order if i not in placed]
    if not remaining:
        _finish(problem, partial, kept)
        return
    # Bound: every open choice could still win its vote, the final indicators theirs.
    best_possible = partial.votes + len(remaining) + FINAL_VOTES - COST_WEIGHT * partial.cost
    if kept:
        floor = kept[-1].score if len(kept) >= KEEP else kept[0].score - KEEP_WITHIN
        if best_possible <= floor + TIE:
            return
    layer = remaining[0]
    options = _options(problem, layer, placed)
    costed = [(option, *_costs(problem, partial.size, option, placed)) for option in options]
    limit = PRUNE_OUTSIDE if problem.corner_at_lowest else PRUNE_GROWTH
    # Convexity: the towel is a rectangle. When every option breaks it, the first stays,
    # penalised by its cost.
    allowed = [c for c in costed if c[1] <= PRUNE_OUTSIDE and c[3] <= limit] or costed[:1]
    scored = []
    for option, outside, overlap, growth, grown in allowed:
        vote = _neighbour_vote(problem, option, placed) if option.how in CHOICES else 0.0
        scored.append((outside + overlap + _growth_weight(problem) * growth, vote, grown, option))
    scored.sort(key=lambda s: COST_WEIGHT * s[0] - s[1])
    if scored[0][3].how in CHOICES:
        del scored[SIDES_PER_LAYER:]  # the paper's two: left or right of what is placed
    for extra, vote, grown, option in scored:
        child = replace(
            partial,
            size=grown,
            placed={**placed, layer: option},
            cost=partial.cost + extra,
            votes=partial.votes + vote,
        )
        _search(problem, child, kept)


def _growth_weight(problem: _Problem) -> float:
    return 1.0 if problem.corner_at_lowest else GROWTH_WEIGHT


def _square_outline_corner(graph: FeatureGraph, layer: Layer, features: TowelFeatures) -> bool:
    lowest = layer.lower
    ends = [layer.nodes[1], layer.nodes[-1]]
    edges = [graph.links[layer.links[0]].edge, graph.links[layer.links[-1]].edge]
    if any(e == HIDDEN or features.edges[e].kind is EdgeKind.FOLD for e in edges):
        return False
    a, b = (graph.points_camera_m[n] - graph.points_camera_m[lowest] for n in ends)
    cos = float(a @ b) / max(float(np.linalg.norm(a) * np.linalg.norm(b)), 1e-9)
    return abs(math.degrees(math.acos(max(-1.0, min(1.0, cos)))) - 90.0) <= SQUARE_DEG


def _options(problem: _Problem, layer: int, placed: dict[int, Placement]) -> list[Placement]:
    """The placements the rules allow: definite through a common edge, else two choices."""
    links = set(problem.layers[layer].links)
    options: list[Placement] = []
    for other, placement in placed.items():
        common = links & set(problem.layers[other].links)
        folds = {k for k in common if problem.graph.links[k].edge in problem.fold_edges}
        # An outline is the towel's border: where two layers share a fold as well, the fold
        # is their axis; where they meet along an outline only, see _behind_folds.
        for link in sorted(folds or common):
            a, b = (
                problem.plane[problem.graph.links[link].upper],
                problem.plane[problem.graph.links[link].lower],
            )
            # Folded over the common edge; or, side by side across it, perhaps one sheet.
            folded = placement.to_towel @ _reflection(a, b)
            options.append(_place(problem, layer, folded, "folding_axis", other))
            if not _same_side(problem, layer, other, a, b):
                options.append(_place(problem, layer, placement.to_towel, "continues", other))
        if common and not folds:
            options.extend(_behind_folds(problem, layer, other, placement))
    if options:
        return _distinct(options)
    base = placed[problem.diagonal].to_towel
    grasp = problem.plane[problem.graph.grasp]
    lowest = problem.plane[problem.layers[problem.diagonal].lower]
    return _distinct(
        [
            _place(problem, layer, base, "as_hung", problem.diagonal),
            _place(problem, layer, base @ _reflection(grasp, lowest), "mirrored", problem.diagonal),
            *_attachments(problem, layer, placed),
        ]
    )


def _behind_folds(
    problem: _Problem, layer: int, other: int, placement: Placement
) -> list[Placement]:
    """Placements for a layer that meets a placed one along an outline only: a sheet seen
    past the placed layer's border (a flap folded behind it, showing beyond its side),
    which is joined to it not there but at one of its folds, folded over it. The rules'
    own two (folded over the outline, or running on across it) stay, for the outline
    perception called so that is a fold."""
    found = []
    for link in problem.layers[other].links:
        if problem.graph.links[link].edge not in problem.fold_edges:
            continue
        a, b = (
            problem.plane[problem.graph.links[link].upper],
            problem.plane[problem.graph.links[link].lower],
        )
        folded = placement.to_towel @ _reflection(a, b)
        found.append(_place(problem, layer, folded, "folding_axis", other))
    return found


def _attachments(problem: _Problem, layer: int, placed: dict[int, Placement]) -> list[Placement]:
    """The layer set against its hanging-view neighbour, along their common line from the
    grasp point, on the neighbour's far side: where the paper's indicators connect a
    layer when no folding axis in view does (its own is hidden)."""
    graph = problem.graph
    nearest = _nearest_neighbour(problem, layer, placed)
    if nearest is None:
        return []
    other, mine, theirs = nearest
    ends = []
    for link in (mine, theirs):
        upper, lower = graph.links[link].upper, graph.links[link].lower
        if graph.grasp not in (upper, lower):
            return []  # the paper's layers meet at the grasp point
        ends.append(lower if upper == graph.grasp else upper)
    ray = problem.plane[ends[0]] - problem.plane[graph.grasp]
    target = placed[other].apply(problem.plane[ends[1]][None])[0]
    own = _towel_polygon(problem, placed[other]).mean(axis=0)
    found = []
    for flip in (False, True):
        option = _place(problem, layer, _rotation_onto(ray, target, flip), "attached", other)
        if _side(target, _towel_polygon(problem, option).mean(axis=0)) * _side(target, own) < 0:
            found.append(option)
    return found


def _nearest_neighbour(
    problem: _Problem, layer: int, placed: dict[int, Placement]
) -> tuple[int, int, int] | None:
    """(placed layer, own link, its link) of the hanging-view neighbour whose edge along
    this layer's is nearest it in length (the paper's indicator), if any."""
    best: tuple[float, int, int, int] | None = None
    for other in placed:
        if (layer, other) not in problem.closest:
            pairs = [
                (abs(_link_length(problem, mine) - _link_length(problem, theirs)), mine, theirs)
                for mine, theirs in _collinear_links(problem, layer, other)
            ]
            problem.closest[layer, other] = min(pairs, default=(math.inf, -1, -1))
        difference, mine, theirs = problem.closest[layer, other]
        if mine >= 0 and (best is None or difference < best[0]):
            best = (difference, other, mine, theirs)
    return None if best is None else best[1:]


def _rotation_onto(ray: FloatArray, target: FloatArray, flip: bool) -> FloatArray:
    """(2, 3) isometry fixing the origin (the held corner) that turns ``ray`` onto
    ``target``'s direction, mirrored first when ``flip``."""
    r = ray / np.linalg.norm(ray)
    if flip:
        r = np.array([r[0], -r[1]])
    t = target / np.linalg.norm(target)
    cos, sin = float(r @ t), float(r[0] * t[1] - r[1] * t[0])
    rotation = np.array([[cos, -sin], [sin, cos]])
    linear = rotation @ (np.diag([1.0, -1.0]) if flip else np.eye(2))
    return np.concatenate([linear, np.zeros((2, 1))], axis=1)


def _side(direction: FloatArray, point: FloatArray) -> float:
    return float(direction[0] * point[1] - direction[1] * point[0])


def _reflection(a: FloatArray, b: FloatArray) -> FloatArray:
    """(3, 3) homogeneous reflection of the plane across the line through a and b."""
    d = (b - a) / np.linalg.norm(b - a)
    n = np.array([-d[1], d[0]])
    m = np.eye(3)
    m[:2, :2] = np.eye(2) - 2.0 * np.outer(n, n)
    m[:2, 2] = 2.0 * (a @ n) * n
    return m


def _same_side(problem: _Problem, i: int, j: int, a: FloatArray, b: FloatArray) -> bool:
    d = b - a
    sides = []
    for layer in (i, j):
        centre = problem.plane[list(problem.layers[layer].nodes)].mean(axis=0)
        sides.append(d[0] * (centre[1] - a[1]) - d[1] * (centre[0] - a[0]))
    return bool(sides[0] * sides[1] > 0.0)


def _distinct(options: list[Placement]) -> list[Placement]:
    result: list[Placement] = []
    for option in options:
        if not any(_same_map(option.to_towel, kept.to_towel) for kept in result):
            result.append(option)
    return result


def _same_map(a: FloatArray, b: FloatArray) -> bool:
    """``np.allclose(a, b, atol=1e-3)`` written out: it runs for every option of every
    partial configuration, and the general function's checks cost more than the test."""
    return bool(np.all(np.abs(a - b) <= 1e-3 + 1e-5 * np.abs(b)))


def _costs(
    problem: _Problem, size: tuple[float, float], option: Placement, placed: dict[int, Placement]
) -> tuple[float, float, float, tuple[float, float]]:
    """(outside, overlap, growth, size) of placing one more layer.

    outside: how far it crosses the towel's sides at the held corner, which the
    diagonal layer fixes; growth: how far it pushes the far sides out (both as
    fractions of the diagonal), since a fold can hide the opposite corner and so
    the towel's true size; overlap: the share of the towel's area it claims that
    placed layers already hold. Then the towel's size with it.
    """
    width, height = size
    polygon = _towel_polygon(problem, option)
    outside = max(0.0, -float(polygon[:, 0].min()), -float(polygon[:, 1].min()))
    far_x, far_y = float(polygon[:, 0].max()), float(polygon[:, 1].max())
    growth = max(0.0, far_x - width) + max(0.0, far_y - height)
    grown = (max(width, far_x), max(height, far_y))
    overlap = 0.0
    for other in placed.values():
        if _boxes_meet(option.box, other.box):
            overlap += _overlap(problem, option, other)
    d = problem.diagonal_m
    return outside / d, overlap / abs(grown[0] * grown[1]), growth / d, grown


def _overlap(problem: _Problem, a: Placement, b: Placement) -> float:
    pair = (a.key, b.key)
    if pair not in problem.overlaps:
        shared = convex_intersection(_ccw(a.polygon), _ccw(b.polygon))
        problem.overlaps[pair] = abs(polygon_area(shared)) if len(shared) >= 3 else 0.0
    return problem.overlaps[pair]


def _towel_polygon(problem: _Problem, placement: Placement) -> FloatArray:
    return placement.polygon


def _boxes_meet(a: tuple[float, float, float, float], b: tuple[float, float, float, float]) -> bool:
    return a[0] <= b[2] and b[0] <= a[2] and a[1] <= b[3] and b[1] <= a[3]


def _ccw(polygon: FloatArray) -> FloatArray:
    return polygon if polygon_area(polygon) >= 0.0 else polygon[::-1]


def _neighbour_vote(problem: _Problem, option: Placement, placed: dict[int, Placement]) -> float:
    """The neighbourhood indicator: a layer lies, unfolded, against the hanging-view
    neighbour whose edge is nearest its own in length. Silent in the paper's Fig. 7
    exceptions: when that neighbour is the diagonal layer, or a layer folded from it that
    covers it whole.
    """
    nearest = _nearest_neighbour(problem, option.layer, placed)
    if nearest is None:
        return 0.0
    other, _, theirs = nearest
    if other == problem.diagonal or _covers_diagonal(problem, other, placed):
        return 0.0
    link = problem.graph.links[theirs]
    ends = placed[other].apply(problem.plane[[link.upper, link.lower]])
    mine_polygon = _towel_polygon(problem, option)
    gap = min(point_segment_distance(p, ends[0], ends[1]) for p in mine_polygon)
    return 1.0 if gap < SIDE_TOLERANCE * problem.diagonal_m else -1.0


def _covers_diagonal(problem: _Problem, layer: int, placed: dict[int, Placement]) -> bool:
    placement = placed.get(layer)
    if placement is None or placement.parent != problem.diagonal:
        return False
    if placement.how != "folding_axis":
        return False
    if layer not in problem.covering:
        mine = _ccw(problem.plane[list(problem.layers[layer].nodes)])
        diagonal = _ccw(problem.plane[list(problem.layers[problem.diagonal].nodes)])
        shared = convex_intersection(diagonal, mine)
        problem.covering[layer] = len(shared) >= 3 and polygon_area(
            shared
        ) >= COVERS * polygon_area(diagonal)
    return problem.covering[layer]


def _collinear_links(problem: _Problem, i: int, j: int) -> list[tuple[int, int]]:
    """Pairs of links, one of each layer, lying along one line in the image: neighbours."""
    pixels, links = problem.graph.pixels, problem.graph.links
    pairs = []
    for a in problem.layers[i].links:
        for b in problem.layers[j].links:
            if a == b:
                continue
            p0, p1 = pixels[links[a].upper], pixels[links[a].lower]
            q0, q1 = pixels[links[b].upper], pixels[links[b].lower]
            u, v = p1 - p0, q1 - q0
            cos = abs(u @ v) / max(np.linalg.norm(u) * np.linalg.norm(v), 1e-9)
            if cos < math.cos(math.radians(NEIGHBOUR_DEG)):
                continue
            if min(_line_distance(q, p0, p1) for q in (q0, q1)) > NEIGHBOUR_PX:
                continue
            pairs.append((a, b))
    return pairs


def _line_distance(p: FloatArray, a: FloatArray, b: FloatArray) -> float:
    d = b - a
    return float(abs(d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0])) / max(np.hypot(*d), 1e-9))


def _link_length(problem: _Problem, link: int) -> float:
    if not problem.lengths:
        links = problem.graph.links
        ends = problem.plane[[[k.upper, k.lower] for k in links]].reshape(len(links), 2, 2)
        problem.lengths.extend(float(np.linalg.norm(e[1] - e[0])) for e in ends)
    return problem.lengths[link]


def _finish(problem: _Problem, partial: _Partial, kept: list[Configuration]) -> None:
    size, upper_side, cost = partial.size, partial.upper_side, partial.cost
    omega = _omega_vote(partial.alpha, upper_side)
    shorter = _shorter_upper_vote(problem, size)
    # The labels cost most of a leaf; with the inclination's vote won, would it be kept?
    if len(kept) >= KEEP and partial.votes + 1.0 + omega + shorter - COST_WEIGHT * cost <= (
        kept[-1].score
    ):
        return
    placements = tuple(partial.placed[i] for i in range(len(problem.layers)))
    labels = _link_labels(problem, size, placements)
    indicators = {
        "neighbourhood": partial.votes,
        "inclination": _inclination_vote(problem, labels),
        "omega": omega,
        "shorter_upper": shorter,
    }
    score = sum(indicators.values()) - COST_WEIGHT * cost
    configuration = Configuration(
        placements=placements,
        size_m=size,
        upper_side=upper_side,
        score=float(score),
        cost=float(cost),
        indicators=indicators,
        link_labels=labels,
    )
    # Configurations that read the towel alike are one answer: keep the better of them.
    same = next(
        (k for k, c in enumerate(kept) if c.link_labels == labels and c.upper_side == upper_side),
        None,
    )
    if same is not None:
        if kept[same].score >= configuration.score:
            return
        kept.pop(same)
    kept.append(configuration)
    kept.sort(key=lambda c: -c.score)
    del kept[KEEP:]


def _link_labels(
    problem: _Problem, size: tuple[float, float], placements: tuple[Placement, ...]
) -> tuple[str, ...]:
    """Each link's side, or fold, from the first layer holding it (outlines aside, below):
    plain floats, since a layer has three or four links and every complete configuration
    is labelled."""
    width, height = size
    tolerance = SIDE_TOLERANCE * problem.diagonal_m
    # Perception's fold or outline call counts, unless the geometry is beyond doubt.
    # A lone layer's rectangle is fitted to that layer, so its geometry checks nothing.
    sure = tolerance * (SURE_FRACTION if len(placements) > 1 else 0.0)
    labels = [""] * len(problem.graph.links)
    fold_sides: dict[int, tuple[str, float]] = {}
    for placement in placements:
        corners = placement.polygon.tolist()
        links = problem.layers[placement.layer].links
        for k, link_index in enumerate(links):
            edge = problem.graph.links[link_index].edge
            fold = edge in problem.fold_edges
            # An outline is the towel's border: one that the first layer holding it put
            # mid-towel (a flap's border over the layer behind) is a later layer's side.
            if labels[link_index] and (labels[link_index] != FOLD or fold or edge == HIDDEN):
                continue
            (x0, y0), (x1, y1) = corners[k], corners[(k + 1) % len(links)]
            distances = (
                max(abs(y0), abs(y1)),
                max(abs(x0), abs(x1)),
                max(abs(x0 - width), abs(x1 - width)),
                max(abs(y0 - height), abs(y1 - height)),
            )
            nearest = min(range(len(SIDES)), key=distances.__getitem__)
            reach = BORDER_FACTOR * tolerance if edge in problem.border_edges else tolerance
            near = distances[nearest] <= (sure if fold else reach)
            labels[link_index] = SIDES[nearest] if near else FOLD
            if fold:
                fold_sides[link_index] = (SIDES[nearest], distances[nearest])
    _label_thin_strips(problem, labels, fold_sides, tolerance)
    return tuple(labels)


def _strip_borders(
    problem: _Problem,
) -> tuple[tuple[tuple[int, ...], tuple[tuple[int, ...], ...]], ...]:
    graph = problem.graph
    by_edge: dict[int, list[int]] = {}
    for k, link in enumerate(graph.links):
        if link.edge != HIDDEN and link.edge not in problem.fold_edges:
            by_edge.setdefault(link.edge, []).append(k)
    found = []
    for links in by_edge.values():
        doubles = tuple(
            tuple(
                j
                for j, other in graph.neighbours(graph.links[k].upper)
                if other == graph.links[k].lower and graph.links[j].edge in problem.fold_edges
            )
            for k in links
        )
        if all(doubles):
            found.append((tuple(links), doubles))
    return tuple(found)


def _label_thin_strips(
    problem: _Problem,
    labels: list[str],
    fold_sides: dict[int, tuple[str, float]],
    tolerance: float,
) -> None:
    """A strip too thin for a layer of its own, folded over a fold: its free border, an
    outline in no layer, doubles fold links between the same junctions all along, and
    lies, unfolded, on the side they lie by (``fold_sides``: fold link -> nearest side
    and how far its farther end is from it)."""
    for links, doubles in problem.strip_borders:
        if any(labels[k] for k in links):
            continue
        beside = {
            next(
                (
                    fold_sides[j][0]
                    for j in folds
                    if j in fold_sides and fold_sides[j][1] <= tolerance
                ),
                None,
            )
            for folds in doubles
        }
        if len(beside) == 1:
            (side,) = beside
            if side is not None:
                for k in links:
                    labels[k] = side


def _inclination_vote(problem: _Problem, labels: tuple[str, ...]) -> float:
    """The shorter edge at the grasp point (likely the upper side) and the shorter one at
    the lowest point (likely the lower side) incline the same way: then a configuration
    that names them upper and lower gains a vote, one that does not loses it.
    """
    graph = problem.graph
    lowest = problem.layers[problem.diagonal].lower
    at_grasp = [i for i, link in enumerate(graph.links) if graph.grasp in (link.upper, link.lower)]
    at_lowest = [i for i, link in enumerate(graph.links) if lowest in (link.upper, link.lower)]
    at_grasp = [i for i in at_grasp if labels[i] and graph.links[i].edge != HIDDEN]
    at_lowest = [i for i in at_lowest if labels[i] and graph.links[i].edge != HIDDEN]
    if not at_grasp or len(at_lowest) < 2:
        return 0.0
    top = min(at_grasp, key=lambda i: _link_length(problem, i))
    bottom = min(at_lowest, key=lambda i: _link_length(problem, i))
    if _slope_sign(problem, top) != _slope_sign(problem, bottom):
        return 0.0
    return 1.0 if labels[top] == "upper" and labels[bottom] == "lower" else -1.0


def _slope_sign(problem: _Problem, link: int) -> float:
    dx, dy = (
        problem.plane[problem.graph.links[link].lower]
        - problem.plane[problem.graph.links[link].upper]
    )
    return math.copysign(1.0, dx * dy)


def _shorter_upper_vote(problem: _Problem, size: tuple[float, float]) -> float:
    """The upper side is the shorter one, by definition of the towel frame."""
    width, height = size
    return float(np.clip((height - width) / (SIZE_SCALE * problem.diagonal_m), -1.0, 1.0))


def _omega_vote(alpha: float, upper_side: str) -> float:
    """The angle test: at the lowest point the lower side is the edge further from the
    diagonal (smaller omega, its complement). alpha > 45 degrees puts it on the image's
    left, which makes the upper side at the grasp point the one on the right."""
    margin = (math.degrees(alpha) - 45.0) / OMEGA_SCALE_DEG
    vote = float(np.clip(margin, -1.0, 1.0))
    return vote if upper_side == "right" else -vote
