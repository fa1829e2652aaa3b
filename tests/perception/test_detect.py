"""Perception on realistic frames: layered towels with sensor noise, judged by their truth."""

from __future__ import annotations

import numpy as np
from unfold_towel.configs.cell import CellConfig
from unfold_towel.perception.features import EdgeClass
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.tasks.perception_bench import score_frame

from tests.conftest import Detect


def test_a_towel_without_folds_is_its_four_sides_and_three_corners(
    config: CellConfig, detect: Detect
) -> None:
    simulated = layered_frame(config, 0)
    features = detect(simulated.frame)
    assert score_frame(features, simulated.truth, 0.0).all_correct
    assert len(features.edges) == 4
    assert all(e.silhouette for e in features.edges)
    # Hanging from a corner with its diagonal down: two sides incline each way.
    classes = sorted(e.edge_class.value for e in features.edges)
    assert classes == ["left", "left", "right", "right"]
    # The two sides of the held corner run up to the grasp point; the lower two do not.
    upper = sorted(features.edges, key=lambda e: e.upper[1])
    assert [e.reaches_grasp for e in upper] == [True, True, False, False]
    lowest = max(features.junctions, key=lambda j: j.pixel[1])
    truth = {c.name: c for c in simulated.truth.corners}
    assert truth["opposite"].pixel is not None
    assert np.linalg.norm(np.subtract(lowest.pixel, truth["opposite"].pixel)) < 8.0


def test_most_noisy_layered_frames_come_out_entirely_right(
    config: CellConfig, detect: Detect
) -> None:
    """A regression guard on 40 frames; the 500-frame figure is the benchmark's."""
    scores = [
        score_frame(detect(f.frame), f.truth, 0.0)
        for f in map(lambda s: layered_frame(config, 5000 + s), range(40))
    ]
    assert sum(s.all_correct for s in scores) >= 30
    found = sum(s.found_edges for s in scores) / sum(s.true_edges for s in scores)
    correct = sum(s.correct_edges for s in scores) / sum(s.detected_edges for s in scores)
    assert found >= 0.95
    assert correct >= 0.95


def test_edges_in_3d_lie_on_the_true_edges(config: CellConfig, detect: Detect) -> None:
    simulated = layered_frame(config, 8)
    features = detect(simulated.frame)
    segments = [(e.points_in_camera[0], e.points_in_camera[-1]) for e in simulated.truth.edges]
    for edge in features.edges:
        for point in edge.points_camera_m:
            gap = min(_distance(point, a, b) for a, b in segments)
            assert gap < 0.02, f"{point} is {gap:.3f} m from every true edge"


def test_same_frame_same_features(config: CellConfig, detect: Detect) -> None:
    frame = layered_frame(config, 11).frame
    a, b = detect(frame), detect(frame)
    assert a.to_dict() == b.to_dict()


def test_vertical_folds_through_the_grasp_point_are_extended_to_it(
    config: CellConfig, detect: Detect
) -> None:
    """Seed 8 has a near-vertical fold from the grasp point, partly hidden at the top."""
    features = detect(layered_frame(config, 8).frame)
    vertical = [e for e in features.edges if e.edge_class is EdgeClass.VERTICAL]
    assert vertical
    assert all(e.reaches_grasp for e in vertical)


def _distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Point to segment, in 3-D."""
    ab = b - a
    t = float(np.clip((p - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))
