"""Ground-truth features, the paper's hand-supplied ones, say what perception's say."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.tasks.hold import grasp_from_cell
from unfold_towel.tasks.perception_bench import aligned_distance, polyline_samples
from unfold_towel.tasks.truth_features import truth_features

from tests.conftest import Detect


@pytest.mark.parametrize("seed", [0, 739, 2028])
def test_true_edges_on_the_silhouette_are_marked_as_perception_marks_them(
    config: CellConfig, detect: Detect, seed: int
) -> None:
    """Topology reads the mark (a border inside the silhouette is a flap's free edge), so
    true features must carry it: every true edge that a detected edge runs along (within
    3 px and 10 degrees over most of it) is marked as that detected edge is."""
    simulated = layered_frame(config, seed)
    frame = simulated.frame
    pixel, point = grasp_from_cell(config, frame.camera_in_base)
    size = (frame.intrinsics.width_in_pixels, frame.intrinsics.height_in_pixels)
    true_edges = truth_features(simulated.truth, pixel, point, size).edges
    detected = detect(frame).edges
    compared = inside = 0
    for edge in true_edges:
        points, directions = polyline_samples(edge.pixels)
        for other in detected:
            if np.mean(aligned_distance(points, directions, other.pixels) <= 3.0) >= 0.8:
                assert edge.silhouette == other.silhouette
                compared += 1
                inside += not edge.silhouette
    assert compared >= 4
    assert seed == 0 or inside >= 1  # the flaps' borders
