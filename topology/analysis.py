"""Features in, the towel's configuration out: layers, ranked configurations, edge labels."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import numpy as np
from unfold_towel.errors import TopologyError
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.features import EdgeKind, TowelFeatures
from unfold_towel.topology.configuration import Configuration, enumerate_configurations
from unfold_towel.topology.graph import HIDDEN, FeatureGraph, build_graph
from unfold_towel.topology.hang_plane import HangPlane, hang_plane
from unfold_towel.topology.layers import Layer, extract_layers

LEVEL_GRAVITY_CAMERA = np.array([0.0, 1.0, 0.0])
"""Gravity in the optical frame of a level camera: straight down the image."""
BORDER_PX = 4.0


@dataclass(frozen=True)
class Analysis:
    features: TowelFeatures
    graph: FeatureGraph
    layers: tuple[Layer, ...]
    diagonal_layer: int
    plane: HangPlane
    plane_xy: FloatArray
    """(n, 2) graph nodes in the hang plane."""
    configurations: tuple[Configuration, ...]
    """Best first."""
    search_complete: bool
    """False when so many layers were open to choice that the enumeration stopped early."""

    @property
    def best(self) -> Configuration:
        return self.configurations[0]

    @property
    def tied(self) -> bool:
        """The runner-up scores as well as the winner and labels the edges otherwise."""
        if len(self.configurations) < 2:
            return False
        first, second = self.configurations[0], self.configurations[1]
        return abs(first.score - second.score) < 1e-6 and self.edge_labels(
            first
        ) != self.edge_labels(second)

    def edge_labels(self, configuration: Configuration) -> dict[int, str]:
        """Per feature edge in some layer: its side of the unfolded towel, or "fold".

        An edge cut into several links takes the label of most of its length.
        """
        votes: dict[int, dict[str, float]] = defaultdict(lambda: defaultdict(float))
        for i, link in enumerate(self.graph.links):
            label = configuration.link_labels[i]
            if label and link.edge != HIDDEN:
                length = float(
                    np.linalg.norm(self.plane_xy[link.upper] - self.plane_xy[link.lower])
                )
                votes[link.edge][label] += length
        return {e: max(v, key=lambda k: v[k]) for e, v in sorted(votes.items())}

    def layer_polygon_m(self, configuration: Configuration, layer: int) -> FloatArray:
        return configuration.polygon_m(layer, self.plane_xy, self.layers)


def analyse(features: TowelFeatures, gravity_camera: FloatArray = LEVEL_GRAVITY_CAMERA) -> Analysis:
    """Sections II-B and III of the seed paper on one feature set."""
    width, height = features.image_size
    gu, gv = features.grasp_pixel
    if not (0.0 <= gu < width and 0.0 <= gv < height):
        raise TopologyError(
            f"grasp pixel ({gu:.0f}, {gv:.0f}) is outside the {width}x{height} image"
        )
    if not features.edges:
        raise TopologyError("no edges: the features form no layer")
    if not any(edge.reaches_grasp for edge in features.edges):
        raise TopologyError(
            f"no edge runs up to the grasp pixel ({gu:.0f}, {gv:.0f}): "
            "it is not where the towel hangs from"
        )
    _check_in_view(features)
    graph = build_graph(features, gravity_camera)
    folds = frozenset(i for i, edge in enumerate(features.edges) if edge.kind is EdgeKind.FOLD)
    layers = extract_layers(graph, folds)
    lowest = min(
        {n for layer in layers for n in layer.nodes if n != graph.grasp},
        key=lambda n: graph.heights_m[n],
    )
    diagonal = next((i for i, layer in enumerate(layers) if layer.lower == lowest), None)
    if diagonal is None:
        raise TopologyError(
            "no layer has the lowest junction as its lower corner: the diagonal layer is missing"
        )
    surface = np.concatenate([edge.points_camera_m for edge in features.edges])
    plane = hang_plane(graph.points_camera_m[graph.grasp], graph.points_camera_m[lowest], surface)
    plane_xy = plane.to_plane(graph.points_camera_m)
    configurations, complete = enumerate_configurations(features, graph, layers, plane_xy, diagonal)
    return Analysis(
        features=features,
        graph=graph,
        layers=layers,
        diagonal_layer=diagonal,
        plane=plane,
        plane_xy=plane_xy,
        configurations=tuple(configurations),
        search_complete=complete,
    )


def _check_in_view(features: TowelFeatures) -> None:
    """A towel running out of the image hides where it hangs lowest, and so its diagonal."""
    width, height = features.image_size
    for edge in features.edges:
        u, v = edge.pixels[:, 0], edge.pixels[:, 1]
        if (
            u.min() < BORDER_PX
            or v.min() < BORDER_PX
            or u.max() > width - 1 - BORDER_PX
            or v.max() > height - 1 - BORDER_PX
        ):
            raise TopologyError(
                "the towel runs out of the image: its lowest point may not be in view; "
                "hang it higher or move the camera back"
            )
