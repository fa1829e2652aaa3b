"""Corners in view, read off the depth: on layered and on simulated physics frames."""

from __future__ import annotations

import numpy as np
from unfold_towel.configs.cell import CellConfig
from unfold_towel.perception.corners import CornerCandidate, corner_candidates
from unfold_towel.perception.detect import detect
from unfold_towel.perception.features import TowelFeatures
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.robots.sim.sources import simulated_frame
from unfold_towel.robots.sim.truth import SimulatedFrame
from unfold_towel.tasks.hold import grasp_from_cell
from unfold_towel.tasks.topology_bench import corner_distance
from unfold_towel.topology.result import infer_topology

NEIGHBOURS = ("neighbour_a", "neighbour_b")


def _corners(
    config: CellConfig, simulated: SimulatedFrame
) -> tuple[TowelFeatures, list[CornerCandidate]]:
    frame = simulated.frame
    pixel, point = grasp_from_cell(config, frame.camera_in_base)
    features, segmentation = detect(frame, (float(pixel[0]), float(pixel[1])), point)
    return features, corner_candidates(frame, segmentation)


def test_a_towel_without_folds_shows_its_two_side_corners_first(config: CellConfig) -> None:
    simulated = layered_frame(config, 0)
    _, corners = _corners(config, simulated)
    truth = {c.name: c.pixel for c in simulated.truth.corners}
    assert len(corners) >= 2
    first_two = [np.asarray(c.pixel) for c in corners[:2]]
    for name in NEIGHBOURS:
        assert min(np.linalg.norm(p - np.asarray(truth[name])) for p in first_two) < 10.0
    assert all(c.square for c in corners[:2])
    # Neither the held corner nor the opposite one is offered.
    for name in ("held", "opposite"):
        far = [np.linalg.norm(np.asarray(c.pixel) - np.asarray(truth[name])) for c in corners]
        assert min(far) > 20.0


def test_on_layered_frames_the_first_corner_is_mostly_one_next_to_the_held_one(
    config: CellConfig,
) -> None:
    """A regression guard on 30 frames (0.90 on seeds 0-199 in the benchmark's reading)."""
    near = judged = 0
    for seed in range(5000, 5030):
        simulated = layered_frame(config, seed)
        _, corners = _corners(config, simulated)
        if not corners:
            continue
        judged += 1
        near += corner_distance(simulated.truth, corners[0].pixel) <= 0.05
    assert judged >= 25
    assert near >= 0.75 * judged


def test_on_draped_cloth_the_corner_in_view_is_found_where_the_mapping_misses(
    config: CellConfig,
) -> None:
    """Physics seed 22, a towel hung with a fold pinched in at the held corner: the layers'
    target lies 30 cm from both neighbouring corners on the towel, while the first corner
    in view is one of them."""
    simulated = simulated_frame(config, "physics", 22)
    features, corners = _corners(config, simulated)
    gravity = simulated.frame.camera_in_base[:3, :3].T @ np.array([0.0, 0.0, -1.0])
    mapped = infer_topology(features, gravity).grasp
    assert mapped is not None
    assert corner_distance(simulated.truth, mapped.pixel) > 0.2
    assert corners
    assert corner_distance(simulated.truth, corners[0].pixel) <= 0.05


def test_a_square_tip_over_cloth_and_one_a_side_from_the_grasp_come_first(
    config: CellConfig,
) -> None:
    """Physics seeds 332 and 326 (development). On 332 a corner lies over another layer,
    a square vertex with farther cloth beyond it; on 326 the corner hangs about 1/sqrt(2)
    of the way to the lowest point, where a square bend of the outline near the bottom
    lay nearer the lowest point. Ordered nearest the lowest point, the first corner in
    view was 12 cm (332) and 15 cm (326) from both neighbouring corners."""
    for seed, over_cloth in ((332, True), (326, False)):
        simulated = simulated_frame(config, "physics", seed)
        _, corners = _corners(config, simulated)
        assert corners
        first = corners[0]
        assert first.square
        assert first.over_cloth is over_cloth
        assert corner_distance(simulated.truth, first.pixel) <= 0.05
        nearest_lowest = min(corners, key=lambda c: (not c.square, c.from_lowest_m))
        assert corner_distance(simulated.truth, nearest_lowest.pixel) > 0.1
