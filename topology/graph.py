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
    for e, edge in enumerate(edges):
        if edge.reaches_grasp:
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
