"""The seed paper's detector failure modes (Section II-A), each provoked on generated frames.

The paper names four: a missing edge, an edge split in two that creates a
false junction, a small spurious edge next to a big one, a missing junction.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.geometry import point_segment_distance
from unfold_towel.perception.assembly import assemble
from unfold_towel.perception.lines import Segment
from unfold_towel.perception.params import PerceptionParams
from unfold_towel.robots.sim.layered import layered_frame, random_layered_towel, render_layered
from unfold_towel.robots.sim.truth import SimulatedFrame
from unfold_towel.tasks.perception_bench import (
    EDGE_DISTANCE_PX,
    aligned_distance,
    polyline_samples,
    score_frame,
    wanted_edges,
)

from tests.conftest import Detect


def _thin_flap(config: CellConfig, seed: int) -> SimulatedFrame:
    """A towel with one flap lying 4 mm in front: the generator's weakest step."""
    rng = np.random.default_rng(seed)
    towel = dataclasses.replace(random_layered_towel(config, rng), gap_m=0.004)
    assert len(towel.pieces) == 2
    return render_layered(config, towel, rng)


def _punched(simulated: SimulatedFrame, centre: np.ndarray, radius: int) -> SimulatedFrame:
    """The frame with the sensor's reading lost in a disc, as dropout does."""
    depth = simulated.frame.depth_m.copy()
    cv2.circle(depth, (int(centre[0]), int(centre[1])), radius, 0.0, -1)
    frame = dataclasses.replace(simulated.frame, depth_m=depth)
    return dataclasses.replace(simulated, frame=frame)


@pytest.mark.parametrize("seed", [14, 20, 38])
def test_missing_edge_a_flap_4_mm_in_front_is_found(
    config: CellConfig, detect: Detect, seed: int
) -> None:
    """At 1.5 m the sensor's depth noise is about the flap's 4 mm; summed along the
    border from where it must start, the step stands clear."""
    simulated = _thin_flap(config, seed)
    features = detect(simulated.frame)
    score = score_frame(features, simulated.truth, 0.0)
    assert score.found_edges == score.true_edges
    assert sum(not e.silhouette for e in features.edges) == 2
    assert score.all_correct


@pytest.mark.parametrize(
    ("seed", "how"),
    [
        (2118, "bridged from the silhouette's corner, refitted to its ridge pixels"),
        (2010, "a ray from a tip 3 px from another tip, both tried"),
        (2099, "leaving a side at 15 degrees from their common corner: no echo"),
        (403, "a ray whose step stands 8 sigmas above the noise"),
        (2318, "a bridge the step search sees 13 px of, with few ridge pixels on them"),
        (4139, "a bridge the step search sees 8 px of, with few ridge pixels on them"),
        (2023, "a bridge not turned by its refit onto other ridge pixels"),
    ],
)
def test_missing_edge_a_flaps_short_border_is_found(
    config: CellConfig, detect: Detect, seed: int, how: str
) -> None:
    """Borders of 20 to 40 px, where a flap's tip meets the outline, were the commonest
    edges missed on layered frames; each seed was missed for one of these reasons."""
    simulated = layered_frame(config, seed)
    score = score_frame(detect(simulated.frame), simulated.truth, 0.0)
    assert score.found_edges == score.true_edges, how
    assert score.correct_edges == score.detected_edges, how


@pytest.mark.parametrize(("seed", "which"), [(0, "silhouette"), (14, "inner")])
def test_split_edge_a_hole_across_an_edge_makes_no_junction(
    config: CellConfig, detect: Detect, seed: int, which: str
) -> None:
    simulated = _thin_flap(config, seed) if which == "inner" else layered_frame(config, seed)
    longest = max(
        (e for e in detect(simulated.frame).edges if e.silhouette == (which == "silhouette")),
        key=lambda e: e.length_px,
    )
    middle = (longest.upper + longest.lower) / 2
    punched = _punched(simulated, middle, 6)
    features = detect(punched.frame)
    score = score_frame(features, punched.truth, 0.0)
    assert score.found_edges == score.true_edges
    assert score.correct_edges == score.detected_edges
    assert score.correct_junctions == score.detected_junctions
    assert all(np.linalg.norm(np.subtract(j.pixel, middle)) > 20 for j in features.junctions)


def test_small_spurious_edge_no_echo_beside_a_strong_step(
    config: CellConfig, detect: Detect
) -> None:
    """A flap 1 cm in front: a difference-of-Gaussians step filter rings beside such a
    step and the ring passes for a second, weaker edge a few pixels away."""
    rng = np.random.default_rng(20)
    towel = dataclasses.replace(random_layered_towel(config, rng), gap_m=0.01)
    simulated = render_layered(config, towel, rng)
    features = detect(simulated.frame)
    assert score_frame(features, simulated.truth, 0.0).all_correct
    for i, a in enumerate(features.edges):
        for b in features.edges[i + 1 :]:
            da, db = a.lower - a.upper, b.lower - b.upper
            cos = abs(float(da @ db)) / (np.linalg.norm(da) * np.linalg.norm(db))
            if cos > np.cos(np.radians(10)):
                gaps = [point_segment_distance(p, a.upper, a.lower) for p in (b.upper, b.lower)]
                assert max(gaps) > 8.0, "two edges lie side by side"


def test_small_spurious_edge_a_short_twin_is_dropped() -> None:
    big = Segment(np.array([100.0, 100.0]), np.array([160.0, 200.0]), True, 1.0, 1.0, 0)
    twin = Segment(np.array([124.0, 137.0]), np.array([139.0, 162.0]), False, 0.8, 1.5, 1)
    chains, _ = assemble(
        [big, twin],
        np.array([0.0, 1.0]),
        np.array([320.0, 90.0]),
        (640, 480),
        PerceptionParams(),
    )
    assert len(chains) == 1
    assert chains[0].silhouette


def test_missing_junction_a_corner_lost_to_dropout_is_still_found(
    config: CellConfig, detect: Detect
) -> None:
    simulated = layered_frame(config, 0)
    corner = np.array(next(c for c in simulated.truth.corners if c.name == "opposite").pixel)
    punched = _punched(simulated, corner, 7)
    features = detect(punched.frame)
    nearest = min(np.linalg.norm(np.subtract(j.pixel, corner)) for j in features.junctions)
    assert nearest <= 8.0
    assert score_frame(features, punched.truth, 0.0).all_correct


def test_missing_junction_a_fold_meeting_the_outline_at_a_shallow_angle(
    config: CellConfig, detect: Detect
) -> None:
    """Seed 26: a fold from the held corner reaches the outline at a few degrees;
    steps are not searched right beside the silhouette, so its end is carried on."""
    simulated = layered_frame(config, 26)
    score = score_frame(detect(simulated.frame), simulated.truth, 0.0)
    assert score.found_junctions == score.true_junctions


@pytest.mark.parametrize("seed", [2073, 2285, 4036])
def test_missing_junction_a_flap_ending_partway_along_a_straight_silhouette(
    config: CellConfig, detect: Detect, seed: int
) -> None:
    """A flap folded to the front along the silhouette, whose fold line runs within a
    few degrees of the outline it meets: past the flap's end the silhouette is the
    outline of the layer behind, not more of the fold (each seed came out as one fold
    edge)."""
    simulated = layered_frame(config, seed)
    features = detect(simulated.frame)
    grasp = np.asarray(features.grasp_pixel)
    for edge in wanted_edges(simulated.truth, grasp):
        points, directions = polyline_samples(edge.pixels)
        distances = [aligned_distance(points, directions, e.pixels) for e in features.edges]
        nearest = np.argmin(distances, axis=0)
        covered = np.min(distances, axis=0) <= EDGE_DISTANCE_PX
        kinds = [features.edges[int(k)].kind.value for k in nearest[covered]]
        assert max(set(kinds), key=kinds.count) == edge.kind, edge.pixels[[0, -1]].tolist()


@pytest.mark.parametrize("seed", [2024, 2720, 4162])
def test_small_spurious_edge_a_border_is_not_carried_on_to_another_flaps_tip(
    config: CellConfig, detect: Detect, seed: int
) -> None:
    """Two flaps whose tips lie a few pixels apart along one's border: a ray from one tip
    along the other's border steps well on most of its length, and it came out as one
    edge joining the tips, the border carried past its end to the other tip."""
    simulated = layered_frame(config, seed)
    features = detect(simulated.frame)
    for edge in (e for e in simulated.truth.edges if e.kind == "outline"):
        a, b = edge.pixels[0], edge.pixels[-1]
        d = (b - a) / np.linalg.norm(b - a)
        for detected in (e for e in features.edges if not e.silhouette):
            ends = detected.pixels[[0, -1]]
            beside = np.abs((ends - a) @ np.array([-d[1], d[0]]))
            if beside.max() > 4.0:
                continue  # not along this border
            along = (ends - a) @ d
            past = max(-along.min(), along.max() - float(np.linalg.norm(b - a)))
            assert past <= 8.0, (edge.pixels[[0, -1]].tolist(), ends.tolist())


@pytest.mark.parametrize("seed", [4314, 4458])
def test_missing_junction_two_silhouette_edges_short_of_one_corner_both_reach_it(
    config: CellConfig, detect: Detect, seed: int
) -> None:
    """A flap's fold on the silhouette meets the outline at 10 degrees, both stopping a few
    pixels short of their corner: the first carried to where their lines cross left
    the other too far beside it to follow, and the corner was lost."""
    simulated = layered_frame(config, seed)
    score = score_frame(detect(simulated.frame), simulated.truth, 0.0)
    assert score.found_junctions == score.true_junctions


@pytest.mark.parametrize("seed", [2740, 4046, 4182, 4738])
def test_missing_edge_a_silhouette_from_a_flaps_tip_below_the_fingers_runs_on_to_them(
    config: CellConfig, detect: Detect, seed: int
) -> None:
    """A flap folded over the front from just below the held corner: its fold, on the
    silhouette, and its border start at its tip, 25 to 45 px under the grasp point. The
    tip is a corner, yet the silhouette runs on from it to the fingers, and the fold is
    the only edge that can take it there; stopped at the tip, the layer behind it closed
    round nothing and was lost."""
    simulated = layered_frame(config, seed)
    features = detect(simulated.frame)
    grasp = np.asarray(features.grasp_pixel)
    tips = [
        e
        for e in features.edges
        if e.silhouette
        and 20.0 < float(np.linalg.norm(e.upper - grasp)) <= 48.0
        and any(
            not o.silhouette and float(np.linalg.norm(o.upper - e.upper)) <= 8.0
            for o in features.edges
        )
    ]
    assert tips
    assert all(e.reaches_grasp for e in tips)
