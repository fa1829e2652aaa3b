"""Junctions and the stretches of edge between them, as the graph the layer search walks.

Perception's junctions may sit at an edge's end or part-way along it (where
another edge ends against it), and edges that run up to the fingers meet at
the grasp point without a junction there. Here every junction and the grasp
point become nodes, and each edge is cut at the nodes along it into links:
the sides from which layers are closed.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from unfold_towel.errors import TopologyError
from unfold_towel.geometry import FloatArray, project_onto_polyline
from unfold_towel.perception.features import TowelFeatures

JUNCTION_ON_EDGE_PX = 12.0
"""A junction farther than this from an edge it names is inconsistent, not imprecise."""
SAME_NODE_PX = 3.0
TOWARDS_GRASP_PX = 12.0
LOOSE_ENDS_PX = 30.0
"""Loose ends whose edges, carried on, meet within this of both ends meet there."""
BEHIND_DEG = 5.0
BEHIND_OFF_PX = 4.0
BEHIND_GAP_PX = 100.0
"""Two edges ending against nearer layers' edges, facing each other across a gap of at
most this, in line within BEHIND_DEG and BEHIND_OFF_PX: one side passing behind a flap."""


HIDDEN = -1
"""The edge index of a hidden link."""


@dataclass(frozen=True)
class Link:
    """The stretch of one edge between two nodes, upper node first; or, with edge HIDDEN,
    the hidden rest of an edge that disappears behind a nearer layer on its way up."""

    edge: int
    upper: int
    lower: int

    def other(self, node: int) -> int:
        return self.lower if node == self.upper else self.upper


@dataclass(frozen=True)
class FeatureGraph:
    pixels: FloatArray
    """(n, 2) node pixels; the last node is the grasp point."""
    points_camera_m: FloatArray
    """(n, 3) node positions in the camera's optical frame."""
    heights_m: FloatArray
    """(n,) height of each node above the grasp point, against gravity (so <= 0 mostly)."""
    links: tuple[Link, ...]
    behind: dict[int, tuple[int, int]] = field(default_factory=dict)
    """Hidden links that carry an edge on behind a nearer layer to where it reappears:
    link index -> the two edges it joins."""

    @property
    def grasp(self) -> int:
        return len(self.pixels) - 1

    def neighbours(self, node: int) -> list[tuple[int, int]]:
        """(link index, node at its other end) for every link at ``node``."""
        return self._adjacency.get(node, [])

    def degree(self, node: int) -> int:
        return len(self.neighbours(node))

    @cached_property
    def _adjacency(self) -> dict[int, list[tuple[int, int]]]:
        adjacency: dict[int, list[tuple[int, int]]] = {}
        for i, link in enumerate(self.links):
            adjacency.setdefault(link.upper, []).append((i, link.lower))
            adjacency.setdefault(link.lower, []).append((i, link.upper))
        return adjacency


def build_graph(features: TowelFeatures, gravity_camera: FloatArray) -> FeatureGraph:
    """Nodes and links of a feature set; inconsistent features raise ``TopologyError``."""
    edges, junctions = features.edges, features.junctions
    grasp_point = np.asarray(features.grasp_point_camera_m, dtype=np.float64)
    pixels = np.array([j.pixel for j in junctions] + [features.grasp_pixel], dtype=np.float64)
    points = np.array(
        [j.point_camera_m for j in junctions] + [features.grasp_point_camera_m], dtype=np.float64
    )
    if not np.all(np.isfinite(pixels)) or not np.all(np.isfinite(points)):
        raise TopologyError("a junction or the grasp point has a non-finite position")
    grasp = len(junctions)
    along: list[list[tuple[float, int]]] = [[] for _ in edges]
    for k, junction in enumerate(junctions):
        for e in junction.edges:
            if not 0 <= e < len(edges):
                raise TopologyError(
                    f"junction {k} names edge {e}, but there are only {len(edges)} edges"
                )
            along_edge, off_edge = project_onto_polyline(edges[e].pixels, pixels[k])
            position, distance = float(along_edge[0]), float(off_edge[0])
            if distance > JUNCTION_ON_EDGE_PX:
                raise TopologyError(
                    f"junction {k} at ({pixels[k, 0]:.0f}, {pixels[k, 1]:.0f}) names edge {e}, "
                    f"which passes {distance:.0f} px away"
                )
            along[e].append((position, k))
    joined_pixels, joined_points = _join_loose_ends(features, along, pixels)
    if joined_pixels:
        pixels = np.concatenate([pixels[:-1], np.array(joined_pixels), pixels[-1:]])
        points = np.concatenate([points[:-1], np.array(joined_points), points[-1:]])
        grasp = len(pixels) - 1
    for e, edge in enumerate(edges):
        if edge.reaches_grasp or _points_to_grasp(edge.pixels, along[e], pixels):
            along[e].append((-np.inf, grasp))
    down = np.asarray(gravity_camera, dtype=np.float64)
    down = down / np.linalg.norm(down)
    heights = -(points - grasp_point) @ down
    # Each edge's nodes from its upper end down.
    orders = [[k for _, k in sorted(stops)] for stops in along]
    links: list[Link] = []
    for e, nodes in enumerate(orders):
        for a, b in itertools.pairwise(nodes):
            if a == b or np.linalg.norm(pixels[a] - pixels[b]) < SAME_NODE_PX:
                continue
            upper, lower = (a, b) if heights[a] >= heights[b] else (b, a)
            links.append(Link(edge=e, upper=upper, lower=lower))
    # An edge whose upper end meets nothing went behind a nearer layer (Fig. 3.b): its
    # hidden part is taken to run up to the grasp point, where every side of the
    # towel's upper layers ends.
    ends = [link.upper for link in links]
    for node in sorted({n for n in ends if n != grasp}):
        if sum(node in (link.upper, link.lower) for link in links) == 1:
            links.append(Link(edge=HIDDEN, upper=grasp, lower=node))
    behind = {}
    for a, b, e, f in _passing_behind(features, orders, pixels):
        if any({a, b} == {link.upper, link.lower} for link in links):
            continue
        upper, lower = (a, b) if heights[a] >= heights[b] else (b, a)
        behind[len(links)] = (e, f)
        links.append(Link(edge=HIDDEN, upper=upper, lower=lower))
    # A top seen again beyond the nearer layer (just above) is not taken on to the grasp.
    reappearing = {n for k in behind for n in (links[k].upper, links[k].lower)}
    for node in _tops_behind(features, orders, pixels):
        if node not in reappearing and not any(
            {node, grasp} == {link.upper, link.lower} for link in links
        ):
            links.append(Link(edge=HIDDEN, upper=grasp, lower=node))
    return FeatureGraph(
        pixels=pixels,
        points_camera_m=points,
        heights_m=heights,
        links=tuple(links),
        behind=behind,
    )


def _tops_behind(features: TowelFeatures, orders: list[list[int]], pixels: FloatArray) -> list[int]:
    """Nodes where an edge's top ends against the inside of another edge (a T-junction,
    Fig. 3.b) and the edge, carried on, runs into the grasp point: a side of an upper
    layer passing behind a nearer one on its way up to the fingers, like an edge whose top
    meets nothing."""
    inside = [set(order[1:-1]) for order in orders]
    grasp = len(pixels) - 1
    found = []
    for e, order in enumerate(orders):
        if len(order) < 2 or grasp in order:
            continue
        top = order[0]
        if not any(top in inside[f] for f in range(len(orders)) if f != e):
            continue
        if _points_to_grasp(features.edges[e].pixels, [], pixels):
            found.append(top)
    return found


def _passing_behind(
    features: TowelFeatures, orders: list[list[int]], pixels: FloatArray
) -> list[tuple[int, int, int, int]]:
    """(node, node, edge, edge): a straight side seen in two pieces, each ending against
    an edge of a nearer layer (a T-junction, Fig. 3.b) and facing the other. The side runs
    on behind that layer, so the layer the side bounds closes across the gap, not round
    the nearer layer's corner."""
    inside = [set(order[1:-1]) for order in orders]
    stems = []
    for e, order in enumerate(orders):
        chord = features.edges[e].pixels[-1] - features.edges[e].pixels[0]
        length = float(np.linalg.norm(chord))
        if len(order) < 2 or length < 1e-9:
            continue
        for end, outward in ((order[0], -1.0), (order[-1], 1.0)):
            if any(end in inside[f] for f in range(len(orders)) if f != e):
                stems.append((e, end, outward * chord / length))
    found = []
    cos = np.cos(np.radians(BEHIND_DEG))
    for i, (e, a, out_a) in enumerate(stems):
        for f, b, out_b in stems[i + 1 :]:
            if e == f or a == b:
                continue
            gap = pixels[b] - pixels[a]
            distance = float(np.linalg.norm(gap))
            if not SAME_NODE_PX < distance <= BEHIND_GAP_PX:
                continue
            ahead = gap / distance
            if float(out_a @ ahead) < cos or float(out_b @ -ahead) < cos:
                continue
            off = abs(float(out_a[0] * gap[1] - out_a[1] * gap[0]))
            if off <= BEHIND_OFF_PX:
                found.append((a, b, e, f))
    return found


def _join_loose_ends(
    features: TowelFeatures, along: list[list[tuple[float, int]]], pixels: FloatArray
) -> tuple[list[FloatArray], list[FloatArray]]:
    """Ends of two edges that meet no junction but lie a few pixels apart meet each other:
    a junction perception missed. Adds each such junction to both edges' stops (numbered
    after the given junctions) and returns the new nodes' pixels and points."""
    loose = []
    for e, edge in enumerate(features.edges):
        for end in (0, len(edge.pixels) - 1):
            if end == 0 and edge.reaches_grasp:
                continue
            p = edge.pixels[end]
            if all(np.linalg.norm(pixels[k] - p) > JUNCTION_ON_EDGE_PX for _, k in along[e]):
                inward = 1 if end == 0 else end - 1
                loose.append((e, end, inward))
    candidates = []
    for i, (e, end, inward) in enumerate(loose):
        for j, (f, end_f, inward_f) in enumerate(loose):
            if j <= i or e == f:
                continue
            a, b = features.edges[e], features.edges[f]
            corner = _meeting(a.pixels[end], a.pixels[inward], b.pixels[end_f], b.pixels[inward_f])
            reach = max(
                float(np.linalg.norm(corner - a.pixels[end])),
                float(np.linalg.norm(corner - b.pixels[end_f])),
            )
            if reach <= LOOSE_ENDS_PX:
                candidates.append((reach, i, j, corner))
    used: set[int] = set()
    new_pixels: list[FloatArray] = []
    new_points: list[FloatArray] = []
    first = len(pixels) - 1  # the grasp point stays last
    for _, i, j, corner in sorted(candidates, key=lambda c: c[0]):
        if i in used or j in used:
            continue
        used |= {i, j}
        k = first + len(new_pixels)
        new_pixels.append(corner)
        ends = []
        for e, end, inward in (loose[i], loose[j]):
            edge = features.edges[e]
            u = edge.pixels[end] - edge.pixels[inward]
            t = float((corner - edge.pixels[end]) @ u) / max(float(u @ u), 1e-9)
            step = edge.points_camera_m[end] - edge.points_camera_m[inward]
            ends.append(edge.points_camera_m[end] + t * step)  # carried on in 3D alike
        new_points.append((ends[0] + ends[1]) / 2.0)
        for e, end, _ in (loose[i], loose[j]):
            along[e].append((0.0 if end == 0 else np.inf, k))
    return new_pixels, new_points


def _meeting(p: FloatArray, p_in: FloatArray, q: FloatArray, q_in: FloatArray) -> FloatArray:
    """Where two edges ending at p and q (coming from p_in and q_in) would meet, carried
    on straight; their ends' midpoint when they run (nearly) parallel."""
    u, v = p - p_in, q - q_in
    cross = float(u[0] * v[1] - u[1] * v[0])
    scale = float(np.linalg.norm(u) * np.linalg.norm(v))
    if abs(cross) < 0.1 * max(scale, 1e-9):
        result: FloatArray = (p + q) / 2.0
        return result
    t = float((q - p)[0] * v[1] - (q - p)[1] * v[0]) / cross
    meeting: FloatArray = p + t * u
    return meeting


def _points_to_grasp(
    polyline: FloatArray, stops: list[tuple[float, int]], pixels: FloatArray
) -> bool:
    """An edge whose upper end meets no junction and which, carried on, runs into the
    grasp point: its top is hidden, and it is taken there (Section II-B, Fig. 3.b)."""
    top, below = polyline[0], polyline[min(1, len(polyline) - 1)]
    if any(np.linalg.norm(pixels[k] - top) <= JUNCTION_ON_EDGE_PX for _, k in stops):
        return False
    grasp = pixels[-1]
    up = top - below
    length = float(np.linalg.norm(up))
    ahead = float((grasp - top) @ up) / max(length, 1e-9)
    if length == 0.0 or ahead <= 0.0:
        return False
    off = abs(float(up[0] * (grasp[1] - top[1]) - up[1] * (grasp[0] - top[0]))) / length
    return off <= TOWARDS_GRASP_PX
