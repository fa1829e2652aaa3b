"""Towel coordinates for every visible towel pixel, beyond the paper.

Each pixel belongs to the nearest-to-the-camera layer whose outline holds it;
its 3D point, in the hang plane, goes through that layer's placement. Towel
pixels that no layer holds (a stretch of surface perception found no edge
around) take the nearest layer's placement.
"""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt
from unfold_towel.geometry import FloatArray
from unfold_towel.topology.analysis import Analysis
from unfold_towel.topology.configuration import Configuration
from unfold_towel.topology.graph import HIDDEN

INSIDE_PX = 3.0
"""An edge of one layer this far inside another's outline shows it is in front."""
TRUSTED_COVERAGE = 0.95
"""Layers that match the visible towel this well (intersection over union) found its
edges. ``bench topology`` counts the frames that reach it (``mapping_trusted_rate``):
0.99 of layered frames, 0.02 of physics frames, where the mapping's target is near a
corner in 2%."""


def front_order(analysis: Analysis) -> list[int]:
    """Layers from the back to the front.

    A layer's own edges are visible where they cross another layer's outline
    only if it lies in front of that layer.
    """
    graph, layers = analysis.graph, analysis.layers
    outlines = [graph.pixels[list(layer.nodes)].astype(np.float32) for layer in layers]
    ahead = np.zeros(len(layers))
    for i, layer in enumerate(layers):
        for j in range(len(layers)):
            if i == j:
                continue
            shared = set(layer.links) & set(layers[j].links)
            for link_index in layer.links:
                link = graph.links[link_index]
                if link_index in shared or link.edge == HIDDEN:
                    continue
                middle = (graph.pixels[link.upper] + graph.pixels[link.lower]) / 2.0
                inside = cv2.pointPolygonTest(
                    outlines[j].reshape(-1, 1, 2), (float(middle[0]), float(middle[1])), True
                )
                if inside > INSIDE_PX:
                    ahead[i] += 1.0
                    ahead[j] -= 1.0
                    break
    return sorted(range(len(layers)), key=lambda i: (ahead[i], i))


def towel_coordinates(
    analysis: Analysis,
    configuration: Configuration,
    points_camera_m: FloatArray,
    mask: npt.NDArray[np.bool_],
) -> npt.NDArray[np.float32]:
    """(h, w, 2) float32 towel (x, y) in metres for the ``mask`` pixels, NaN elsewhere.

    ``points_camera_m`` is the (h, w, 3) point image of the depth frame.
    """
    h, w = mask.shape
    owner = np.full((h, w), -1, dtype=np.int32)
    for layer in front_order(analysis):
        polygon = np.round(analysis.graph.pixels[list(analysis.layers[layer].nodes)])
        cv2.fillPoly(owner, [polygon.astype(np.int32).reshape(-1, 1, 2)], int(layer))
    unowned = mask & (owner < 0)
    if np.any(unowned):
        # Nearest layer: distance to each layer's outline area, smallest wins.
        nearest = np.full((h, w), np.inf, dtype=np.float32)
        for layer in range(len(analysis.layers)):
            outside = (owner != layer).astype(np.uint8)
            distance = cv2.distanceTransform(outside, cv2.DIST_L2, 3)
            closer = unowned & (distance < nearest)
            nearest[closer] = distance[closer]
            owner[closer] = layer
    result = np.full((h, w, 2), np.nan, dtype=np.float32)
    for layer, placement in enumerate(configuration.placements):
        rows, cols = np.nonzero(mask & (owner == layer))
        if rows.size == 0:
            continue
        plane = analysis.plane.to_plane(points_camera_m[rows, cols])
        result[rows, cols] = placement.apply(plane).astype(np.float32)
    return result


def layer_coverage(analysis: Analysis, mask: npt.NDArray[np.bool_]) -> float:
    """Intersection over union of the layers' outlines with the visible towel.

    The mapping is only as good as the layers' account of the cloth: where they
    leave much of the towel unexplained, or reach past it, the edges behind them
    were not the towel's, and a grasp target read off that mapping is unfounded.
    """
    covered = np.zeros(mask.shape, dtype=np.uint8)
    for layer in analysis.layers:
        polygon = np.round(analysis.graph.pixels[list(layer.nodes)]).astype(np.int32)
        cv2.fillPoly(covered, [polygon.reshape(-1, 1, 2)], 1)
    layers = covered.astype(bool)
    union = int(np.count_nonzero(layers | mask))
    return float(np.count_nonzero(layers & mask)) / union if union else 0.0
