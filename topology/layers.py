"""The towel's visible surface as overlapping flat layers (seed paper, Section II-B).

The paper's iterative procedure: take the lowest corner not yet examined,
follow its two edges up to the junctions they lead to, and close a layer:
a triangle when those two are joined by an edge, a quadrilateral when both
join the same higher junction. A junction is the lower corner of at most one
layer, and one with N edges serves at most N - 1 layers. Layers overlap: a
flap folded over the front hides part of the layer it lies on, and both are
whole layers here, as the paper draws them.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from unfold_towel.errors import TopologyError
from unfold_towel.geometry import polygon_area
from unfold_towel.topology.graph import HIDDEN, FeatureGraph

LEVEL_M = 0.005
"""Nodes closer in height than this are level: neither leads up from the other."""
MAX_SIDE_LINKS = 16
MAX_WAYS = 5000
"""Ways up one side of a corner beyond which the features are a tangle, not layers.
Layered towels stay below it (``bench topology --source layered`` gives the same
results with it as without); the 50 edge stretches of a crumpled physics frame
(``bench topology --source physics --seed 100``) gave too many to enumerate, and the
pairs of ways to try grow with their square."""
MAX_PAIRS = 1_000_000
"""Pairs of ways up either side of a corner beyond which the same holds."""
KINK_DEG = 25.0
"""An outline turning less than this at a node is kinked there, not cornered."""
CONCAVE_PX = 10.0
"""A layer's outline may dent inwards by this much (noise, a bent edge)."""


@dataclass(frozen=True)
class Layer:
    nodes: tuple[int, ...]
    """Corners, the lower corner first, then round the polygon."""
    links: tuple[int, ...]
    """links[i] joins nodes[i] and nodes[(i + 1) % len(nodes)]."""
    shape: str
    """"triangle" or "quadrilateral": the corners where the outline turns, not its kinks."""

    @property
    def lower(self) -> int:
        return self.nodes[0]


def extract_layers(graph: FeatureGraph, fold_edges: frozenset[int]) -> tuple[Layer, ...]:
    """Every layer the procedure closes, in the order it closes them (lowest first).

    A fold counts as two edges at a junction: it is where two sheets of towel turn
    into each other, and both sheets can be layers with a corner there.
    """
    heights = graph.heights_m
    budget = [
        max(
            sum(1 + (graph.links[link].edge in fold_edges) for link, _ in graph.neighbours(n)) - 1,
            0,
        )
        for n in range(len(heights))
    ]
    layers: list[Layer] = []
    order = sorted(range(graph.grasp), key=lambda n: heights[n])
    for corner in order:
        ups = _ups(graph, corner)
        if len(ups) < 2 or budget[corner] <= 0:
            continue
        # Widest pair first: a corner's outermost edges bound the layer it is lowest in.
        pairs = sorted(itertools.combinations(range(len(ups)), 2), key=lambda ij: ij[0] - ij[1])
        used = _used(layers)
        for i, j in pairs:
            layer = _close(graph, corner, ups[i], ups[j], budget, used, widest=True)
            if layer is not None:
                _take(layers, layer, budget)
                break
    # An edge rising from a corner between that layer's two leaves a nearer layer lying on
    # it, with the same lower corner: closed by that edge and its neighbour, innermost.
    for corner in order:
        used = _used(layers)
        ups = _ups(graph, corner)
        for k, (link, _) in enumerate(ups):
            if link in used or not 0 < k < len(ups) - 1:
                continue
            closed = [
                _close(graph, corner, ups[min(k, m)], ups[max(k, m)], budget, used, widest=False)
                for m in (k - 1, k + 1)
            ]
            found = [c for c in closed if c is not None]
            if found:
                _take(layers, min(found, key=lambda c: _area(graph, list(c.nodes))), budget)
    if not layers:
        raise TopologyError(
            f"the features form no layer: {len(graph.links)} edge stretches between "
            f"{len(heights) - 1} junctions and the grasp point close no triangle or quadrilateral"
        )
    return tuple(layers + _strips(graph, layers, fold_edges))


def _strips(graph: FeatureGraph, layers: list[Layer], fold_edges: frozenset[int]) -> list[Layer]:
    """Layers lying on another from its lower corner on: a strip folded over along a side.

    Such a strip's lower corner and lower edge coincide with those of the layer
    beneath, which the procedure has already closed, so the strip is left with
    one edge of its own running across that layer. That edge cuts the layer in
    two; the part whose outline holds a fold is the strip, folded over along it.
    """
    used = {graph.links[k].edge for layer in layers for k in layer.links}
    found: list[Layer] = []
    for edge in sorted({link.edge for link in graph.links} - used - {HIDDEN}):
        links = [k for k, link in enumerate(graph.links) if link.edge == edge]
        ends = {n for k in links for n in (graph.links[k].upper, graph.links[k].lower)}
        inner = {
            n
            for k in links
            for n in (graph.links[k].upper, graph.links[k].lower)
            if sum(n in (graph.links[j].upper, graph.links[j].lower) for j in links) == 2
        }
        tips = sorted(ends - inner)
        if len(tips) != 2 or inner:
            continue  # a single stretch between two junctions only
        taken = {k for layer in layers for k in layer.links}
        for layer in layers:
            for a, b in (tips, tips[::-1]):
                if a not in layer.nodes:
                    continue
                # From b back into the layer: directly, or by one more edge of the strip's
                # own (its top, when that ends on the layer's outline beside the corner).
                ways = [([b], [links[0]])] if b in layer.nodes else []
                ways += [
                    ([c, b], [k, links[0]])
                    for k, c in graph.neighbours(b)
                    if k not in taken and c in layer.nodes and c != a
                ]
                for path, closing in ways:
                    piece = _folded_piece(graph, layer, a, path, closing, fold_edges)
                    if piece is not None:
                        found.append(piece)
                        break
                else:
                    continue
                break
            else:
                continue
            break
    return found


def _folded_piece(
    graph: FeatureGraph,
    layer: Layer,
    a: int,
    path: list[int],
    closing: list[int],
    fold_edges: frozenset[int],
) -> Layer | None:
    """The part of ``layer`` cut off by the path from ``path[0]`` (a node of it) through
    the rest of ``path`` to ``a``, along ``closing`` links, if just one part holds a fold."""
    k = len(layer.nodes)
    i, j = layer.nodes.index(a), layer.nodes.index(path[0])
    middle = path[1:]
    pieces = []
    for start, stop in ((i, j), (j, i)):
        nodes = [layer.nodes[(start + t) % k] for t in range((stop - start) % k + 1)]
        links = [layer.links[(start + t) % k] for t in range((stop - start) % k)]
        if start == i:  # a ... path[0], then on through the path back to a
            pieces.append(([*nodes, *middle], [*links, *closing]))
        else:  # path[0] ... a, then back along the path reversed
            pieces.append(([*nodes, *middle[::-1]], [*links, *closing[::-1]]))
    if any(len(nodes) < 3 for nodes, _ in pieces):
        return None  # the edge doubles one of the layer's own: it cuts nothing off
    folded = [
        p
        for p in pieces
        if any(graph.links[x].edge in fold_edges for x in p[1][: len(p[1]) - len(closing)])
    ]
    if len(folded) == 2:
        # The layer's other side is a fold too (its edge folded behind): the strip is
        # the piece that keeps the layer's lower corner, which it shares.
        folded = [p for p in folded if layer.lower in p[0]]
    if len(folded) != 1:
        return None
    nodes, links = folded[0]
    lowest = min(range(len(nodes)), key=lambda t: graph.heights_m[nodes[t]])
    nodes = nodes[lowest:] + nodes[:lowest]
    links = links[lowest:] + links[:lowest]
    return Layer(nodes=tuple(nodes), links=tuple(links), shape=_shape(graph, nodes))


def _ups(graph: FeatureGraph, corner: int) -> list[tuple[int, int]]:
    """(link, node) of the edges rising from a corner, from left to right."""
    heights = graph.heights_m
    ups = [
        (link, other)
        for link, other in graph.neighbours(corner)
        if heights[other] > heights[corner] - LEVEL_M  # a level bottom edge leads on too
    ]
    return sorted(ups, key=lambda up: _bearing(graph, corner, up[1]))


def _take(layers: list[Layer], layer: Layer, budget: list[int]) -> None:
    layers.append(layer)
    for node in layer.nodes:
        budget[node] -= 1


def _close(
    graph: FeatureGraph,
    corner: int,
    left: tuple[int, int],
    right: tuple[int, int],
    budget: list[int],
    used: set[int],
    widest: bool,
) -> Layer | None:
    """The layer above ``corner`` between two of its edges, if the edges close one.

    Each side climbs from the corner through junctions that are not corners of
    this layer (a junction part-way along its edge, where a nearer layer's edge
    ends against it; a kink where a fold cuts a corner). Of the ways the two sides
    close, the widest is the layer: its outline is outermost, and the edges of
    nearer layers lie inside it.
    """
    best: tuple[tuple[float, int], list[int], list[int]] | None = None
    rights = [
        (nodes, links, set(nodes[:-1])) for nodes, links in _sides(graph, corner, right, budget)
    ]
    lefts = _sides(graph, corner, left, budget)
    if len(lefts) * len(rights) > MAX_PAIRS:
        raise TopologyError(
            f"the features are a tangle, not layers: {len(lefts)} by {len(rights)} ways "
            f"lead up either side of one corner through {len(graph.heights_m) - 1} junctions"
        )
    for left_nodes, left_links in lefts:
        before_end = set(left_nodes[:-1])
        for right_nodes, right_links, right_before_end in rights:
            if before_end & set(right_nodes) or right_before_end & {left_nodes[-1]}:
                continue  # the sides cross before they close
            closed = _join(graph, corner, left_nodes, left_links, right_nodes, right_links)
            if closed is None:
                continue
            nodes, links = closed
            if len(nodes) < 3 or len(set(nodes)) != len(nodes):
                continue
            if any(budget[n] <= 0 for n in nodes):
                continue
            # Two edges between the same junctions (a flap's border over the side of the
            # layer behind): each layer keeps its own, so the later takes the edge unused.
            rank = (_area(graph, nodes) * (1.0 if widest else -1.0), -len(used.intersection(links)))
            if (best is None or rank > best[0]) and _convex(graph, nodes):
                best = (rank, nodes, links)
    if best is None:
        return None
    _, nodes, links = best
    return Layer(nodes=tuple(nodes), links=tuple(links), shape=_shape(graph, nodes))


def _used(layers: list[Layer]) -> set[int]:
    return {k for layer in layers for k in layer.links}


def _sides(
    graph: FeatureGraph, corner: int, first: tuple[int, int], budget: list[int]
) -> list[tuple[list[int], list[int]]]:
    """Every way up from a corner that starts along ``first``: (nodes, links) climbing,
    through junctions that can still serve a layer.

    A way that already bends both ways is dropped as it grows: it is part of the
    outline of any layer it closes, which then fails :func:`_convex` at the same
    nodes. Without this the ways multiply with every junction a dense tangle of
    edges adds (a crumpled towel's frame took minutes); with it they stay few.
    """
    heights = graph.heights_m
    pixels = graph.pixels
    found: list[tuple[list[int], list[int]]] = []
    # (nodes, links, least and greatest offset of the nodes before the last)
    stack = [([first[1]], [first[0]], math.inf, -math.inf)]
    while stack:
        nodes, links, least, most = stack.pop()
        found.append((nodes, links))
        if len(found) > MAX_WAYS:
            raise TopologyError(
                f"the features are a tangle, not layers: over {MAX_WAYS} ways lead up from "
                f"one corner through {len(heights) - 1} junctions"
            )
        node = nodes[-1]
        if node == graph.grasp or len(links) >= MAX_SIDE_LINKS:
            continue
        before = pixels[nodes[-2] if len(nodes) > 1 else corner]
        # A side that passes behind a nearer layer goes on behind it, not round it.
        onward = graph.neighbours(node)
        if graph.behind:
            arriving = graph.links[links[-1]].edge
            onward = [n for n in onward if arriving in graph.behind.get(n[0], ())] or onward
        for link, other in onward:
            if other in nodes or budget[other] <= 0:
                continue
            if heights[other] <= heights[node] + LEVEL_M:
                continue
            offset = _offset(before, pixels[node], pixels[other])
            low, high = min(least, offset), max(most, offset)
            if low <= -CONCAVE_PX and high >= CONCAVE_PX:
                continue
            stack.append(([*nodes, other], [*links, link], low, high))
    return found


def _offset(before: np.ndarray, at: np.ndarray, after: np.ndarray) -> float:
    """How far ``at`` stands off the line from ``before`` to ``after``, signed by side:
    what :func:`_convex` measures at each corner of an outline, and :func:`_sides` as a
    way grows."""
    chord = after - before
    length = max(math.hypot(float(chord[0]), float(chord[1])), 1e-9)
    return float(chord[0] * (at[1] - before[1]) - chord[1] * (at[0] - before[0])) / length


def _join(
    graph: FeatureGraph,
    corner: int,
    left_nodes: list[int],
    left_links: list[int],
    right_nodes: list[int],
    right_links: list[int],
) -> tuple[list[int], list[int]] | None:
    """The polygon two sides close: meeting at one node, joined by an edge, or both
    joined to one higher node."""
    a, b = left_nodes[-1], right_nodes[-1]
    down = right_nodes[::-1][1:]
    if a == b:
        return [corner, *left_nodes, *down], [*left_links, *right_links[::-1]]
    at_a = {other: link for link, other in graph.neighbours(a) if link != left_links[-1]}
    at_b = {other: link for link, other in graph.neighbours(b) if link != right_links[-1]}
    if b in at_a:
        return [corner, *left_nodes, b, *down], [*left_links, at_a[b], *right_links[::-1]]
    heights = graph.heights_m
    tops = [c for c in set(at_a) & set(at_b) if heights[c] > heights[corner] + LEVEL_M]
    if not tops:
        return None
    top = max(tops, key=lambda c: heights[c])
    return (
        [corner, *left_nodes, top, b, *down],
        [*left_links, at_a[top], at_b[top], *right_links[::-1]],
    )


def _convex(graph: FeatureGraph, nodes: list[int]) -> bool:
    """Whether the outline bulges one way only, up to a few pixels: a flat piece of a
    folded rectangle is convex, and nearer layers' edges that stick out past it are not
    its outline. Each corner is measured by how far it stands off the line through its
    neighbours, which stays steady where a short edge's direction would not."""
    a = graph.pixels[nodes]
    offsets = [_offset(a[k - 1], a[k], a[(k + 1) % len(a)]) for k in range(len(a))]
    return min(offsets) > -CONCAVE_PX or max(offsets) < CONCAVE_PX


def _area(graph: FeatureGraph, nodes: list[int]) -> float:
    return abs(polygon_area(graph.pixels[nodes]))


def _shape(graph: FeatureGraph, nodes: list[int]) -> str:
    points = graph.pixels[nodes]
    turns = 0
    for k in range(len(points)):
        a, b = points[k] - points[k - 1], points[(k + 1) % len(points)] - points[k]
        cos = float(a @ b) / max(float(np.linalg.norm(a) * np.linalg.norm(b)), 1e-9)
        turns += math.degrees(math.acos(max(-1.0, min(1.0, cos)))) > KINK_DEG
    return "triangle" if turns <= 3 else "quadrilateral"


def _bearing(graph: FeatureGraph, origin: int, node: int) -> float:
    """Direction from ``origin`` to ``node`` in the image, clockwise from straight left."""
    du, dv = graph.pixels[node] - graph.pixels[origin]
    return math.atan2(-dv, -du) % (2 * math.pi)
