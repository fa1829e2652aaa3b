"""Junctions and the stretches of edge between them, as the graph the layer search walks.

Perception's junctions may sit at an edge's end or part-way along it (where
another edge ends against it), and edges that run up to the fingers meet at
the grasp point without a junction there. Here every junction and the grasp
point become nodes, and each edge is cut at the nodes along it into links:
the sides from which layers are closed.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from unfold_towel.errors import TopologyError
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.features import TowelFeatures

JUNCTION_ON_EDGE_PX = 12.0
"""A junction farther than this from an edge it names is inconsistent, not imprecise."""
SAME_NODE_PX = 3.0
TOWARDS_GRASP_PX = 12.0
LOOSE_ENDS_PX = 16.0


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
            position, distance = _position_on(edges[e].pixels, pixels[k])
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
    links: list[Link] = []
    for e, stops in enumerate(along):
        nodes = [k for _, k in sorted(stops)]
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
    return FeatureGraph(
        pixels=pixels, points_camera_m=points, heights_m=heights, links=tuple(links)
    )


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
                loose.append((e, end, p, edge.points_camera_m[end]))
    pairs = sorted(
        (float(np.linalg.norm(a[2] - b[2])), i, j)
        for i, a in enumerate(loose)
        for j, b in enumerate(loose)
        if i < j and a[0] != b[0]
    )
    used: set[int] = set()
    new_pixels: list[FloatArray] = []
    new_points: list[FloatArray] = []
    first = len(pixels) - 1  # the grasp point stays last
    for distance, i, j in pairs:
        if distance > LOOSE_ENDS_PX or i in used or j in used:
            continue
        used |= {i, j}
        k = first + len(new_pixels)
        new_pixels.append((loose[i][2] + loose[j][2]) / 2.0)
        new_points.append((loose[i][3] + loose[j][3]) / 2.0)
        for e, end, _, _ in (loose[i], loose[j]):
            position = 0.0 if end == 0 else np.inf
            along[e].append((position, k))
    return new_pixels, new_points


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


def _position_on(polyline: FloatArray, point: FloatArray) -> tuple[float, float]:
    """Arc length along ``polyline`` of the point nearest ``point``, and the distance to it."""
    best_s, best_d, travelled = 0.0, np.inf, 0.0
    for a, b in itertools.pairwise(polyline):
        ab = b - a
        length = float(np.hypot(ab[0], ab[1]))
        t = 0.0 if length == 0.0 else float(np.clip((point - a) @ ab / length**2, 0.0, 1.0))
        d = float(np.hypot(*(a + t * ab - point)))
        if d < best_d:
            best_s, best_d = travelled + t * length, d
        travelled += length
    return best_s, best_d
