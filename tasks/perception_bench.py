"""``unfold-towel bench perception``: detected features against simulated ground truth.

This module wires the simulator to perception and reads ground truth to
judge; perception itself never sees it. Matching follows the issue: an edge
agrees with a true one within 5 px and 10 degrees, a junction within 8 px.
"""

from __future__ import annotations

import itertools
import statistics
import time
from dataclasses import asdict, dataclass

import cv2
import numpy as np
from unfold_towel.configs.cell import CellConfig
from unfold_towel.errors import PerceptionError
from unfold_towel.geometry import (
    FloatArray,
    point_polyline_distance,
)
from unfold_towel.perception.detect import detect_features
from unfold_towel.perception.features import TowelFeatures
from unfold_towel.robots.sim.sources import simulated_frame
from unfold_towel.robots.sim.truth import EdgeTruth, FrameTruth
from unfold_towel.tasks.hold import grasp_from_cell

EDGE_DISTANCE_PX = 5.0
EDGE_ANGLE_DEG = 10.0
JUNCTION_DISTANCE_PX = 8.0
GRASP_ZONE_PX = 16.0
"""True junctions this close to the grasp pixel (4 cm at 1.5 m) are where edges disappear
into the fingers: the grasp point, which perception always reports."""
COVERED_FRACTION = 0.7
"""An edge is found (or correct) when this much of its length agrees."""
MIN_TRUE_EDGE_PX = 20.0
"""Shorter visible stretches (outside the grasp zone) are not asked for; detections on them
are not penalised."""


@dataclass(frozen=True)
class FrameScore:
    true_edges: int
    found_edges: int
    detected_edges: int
    correct_edges: int
    true_junctions: int
    found_junctions: int
    detected_junctions: int
    correct_junctions: int
    kind_matches: int
    elapsed_ms: float

    @property
    def all_correct(self) -> bool:
        return (
            self.found_edges == self.true_edges
            and self.correct_edges == self.detected_edges
            and self.found_junctions == self.true_junctions
            and self.correct_junctions == self.detected_junctions
        )


@dataclass(frozen=True)
class PerceptionBench:
    source: str
    frames: int
    edge_recall: float
    edge_precision: float
    junction_recall: float
    junction_precision: float
    frames_all_correct: float
    edge_kind_accuracy: float
    """Outline or fold, among correct edges: judged apart from frames_all_correct."""
    median_ms: float
    floor_median_ms: float
    """cv2.Canny plus cv2.HoughLinesP on the same frames: a floor, not a rival."""
    failed_frames: int
    """Frames where perception raised (counted as all wrong)."""

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def score_frame(features: TowelFeatures, truth: FrameTruth, elapsed_ms: float) -> FrameScore:
    grasp = np.asarray(features.grasp_pixel, dtype=float)
    detected = [e.pixels for e in features.edges]
    wanted = wanted_edges(truth, grasp)
    truth_lines = [e.pixels for e in truth.edges]
    found = sum(_covered(e.pixels, detected, grasp) >= COVERED_FRACTION for e in wanted)
    correct = 0
    kind_matches = 0
    for edge in features.edges:
        if _covered(edge.pixels, truth_lines, grasp) >= COVERED_FRACTION:
            correct += 1
            best = _best_truth(edge.pixels, truth.edges, grasp)
            kind_matches += int(best.kind == edge.kind.value)
    wanted_junctions = _wanted_junctions(truth, wanted, grasp)
    detected_j = np.array([j.pixel for j in features.junctions]).reshape(-1, 2)
    all_truth_j = truth.junctions.reshape(-1, 2)
    found_j = sum(_near_any(j, detected_j, JUNCTION_DISTANCE_PX) for j in wanted_junctions)
    correct_j = sum(
        _near_any(j, all_truth_j, JUNCTION_DISTANCE_PX)
        or float(np.linalg.norm(j - grasp)) <= GRASP_ZONE_PX
        for j in detected_j
    )
    return FrameScore(
        true_edges=len(wanted),
        found_edges=found,
        detected_edges=len(features.edges),
        correct_edges=correct,
        true_junctions=len(wanted_junctions),
        found_junctions=found_j,
        detected_junctions=len(detected_j),
        correct_junctions=correct_j,
        kind_matches=kind_matches,
        elapsed_ms=elapsed_ms,
    )


def run_perception_bench(cell: CellConfig, source: str, count: int, seed: int) -> PerceptionBench:
    """Score ``count`` frames from ``seed`` on; timings on one core, as the goal is set."""
    cv2.setNumThreads(1)
    scores: list[FrameScore] = []
    floor_ms: list[float] = []
    failed = 0
    for k in range(count):
        simulated = simulated_frame(cell, source, seed + k)
        frame, truth = simulated.frame, simulated.truth
        pixel, point = grasp_from_cell(cell, frame.camera_in_base)
        start = time.perf_counter()
        try:
            features = detect_features(frame, (float(pixel[0]), float(pixel[1])), point)
        except PerceptionError:  # scored as a frame with nothing right
            failed += 1
            wanted = wanted_edges(truth, pixel)
            true_junctions = len(_wanted_junctions(truth, wanted, pixel))
            scores.append(FrameScore(len(wanted), 0, 0, 0, true_junctions, 0, 0, 0, 0, 0.0))
            continue
        elapsed = (time.perf_counter() - start) * 1000.0
        scores.append(score_frame(features, truth, elapsed))
        floor_ms.append(_floor_ms(frame.depth_m))
    timed = [s.elapsed_ms for s in scores if s.elapsed_ms > 0]
    correct_edges = sum(s.correct_edges for s in scores)
    return PerceptionBench(
        source=source,
        frames=count,
        edge_recall=_ratio(sum(s.found_edges for s in scores), sum(s.true_edges for s in scores)),
        edge_precision=_ratio(correct_edges, sum(s.detected_edges for s in scores)),
        junction_recall=_ratio(
            sum(s.found_junctions for s in scores), sum(s.true_junctions for s in scores)
        ),
        junction_precision=_ratio(
            sum(s.correct_junctions for s in scores), sum(s.detected_junctions for s in scores)
        ),
        frames_all_correct=_ratio(sum(s.all_correct for s in scores), len(scores)),
        edge_kind_accuracy=_ratio(sum(s.kind_matches for s in scores), correct_edges),
        median_ms=round(statistics.median(timed), 2) if timed else 0.0,
        floor_median_ms=round(statistics.median(floor_ms), 2) if floor_ms else 0.0,
        failed_frames=failed,
    )


def _floor_ms(depth_m: np.ndarray) -> float:
    """The cheapest classic edge-and-line detector on the same frame."""
    start = time.perf_counter()
    image = np.clip(depth_m * (255.0 / 3.5), 0, 255).astype(np.uint8)
    edges = cv2.Canny(image, 20, 60)
    cv2.HoughLinesP(edges, 1.0, np.pi / 180, 30, minLineLength=20, maxLineGap=5)
    return (time.perf_counter() - start) * 1000.0


def wanted_edges(truth: FrameTruth, grasp_pixel: FloatArray) -> list[EdgeTruth]:
    """True edges with at least 20 px visible outside the grasp zone, inside which the
    fingers hide how the towel meets them."""
    return [
        e
        for e in truth.edges
        if (_outside(polyline_samples(e.pixels)[0], grasp_pixel)).sum() >= MIN_TRUE_EDGE_PX
    ]


def _outside(points: FloatArray, grasp_pixel: FloatArray) -> np.ndarray:
    mask: np.ndarray = np.linalg.norm(points - grasp_pixel, axis=1) > GRASP_ZONE_PX
    return mask


def _wanted_junctions(
    truth: FrameTruth, wanted: list[EdgeTruth], grasp_pixel: FloatArray
) -> FloatArray:
    """True junctions that the matching rules can tell apart from a straight edge.

    Asked for: at an end of an edge that is asked for, where another edge that is
    asked for meets it at more than the 10 degrees within which one straight edge
    matches both; not at the grasp point, which perception reports as such, and
    not at the image's border, where the generator cuts edges off.
    """
    height, width = truth.towel_ab.shape[:2]
    r = JUNCTION_DISTANCE_PX
    keep = []
    for j in truth.junctions.reshape(-1, 2):
        if float(np.linalg.norm(j - grasp_pixel)) <= GRASP_ZONE_PX:
            continue
        if not (r <= j[0] <= width - 1 - r and r <= j[1] <= height - 1 - r):
            continue  # edges cut by the image border end there, meeting or not
        ends = [e for e in wanted if min(np.linalg.norm(e.pixels[[0, -1]] - j, axis=1)) <= 3.0]
        through = [e for e in wanted if point_polyline_distance(j, e.pixels) <= 3.0]
        if any(
            _angle_deg(_direction(a.pixels), _direction(b.pixels)) > EDGE_ANGLE_DEG
            for a in ends
            for b in through
            if a is not b
        ):
            keep.append(j)
    return np.array(keep).reshape(-1, 2)


def _direction(polyline: FloatArray) -> FloatArray:
    d = polyline[-1] - polyline[0]
    result: FloatArray = d / max(float(np.linalg.norm(d)), 1e-9)
    return result


def _angle_deg(u: FloatArray, v: FloatArray) -> float:
    return float(np.degrees(np.arccos(min(abs(float(u @ v)), 1.0))))


def _near_any(point: FloatArray, others: FloatArray, radius: float) -> bool:
    return bool(len(others)) and float(np.min(np.linalg.norm(others - point, axis=1))) <= radius


def polyline_samples(polyline: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Points every pixel along a polyline, with the unit direction at each."""
    points, directions = [], []
    for a, b in itertools.pairwise(polyline):
        length = float(np.linalg.norm(b - a))
        if length < 1e-9:
            continue
        count = max(int(length), 1)
        s = (np.arange(count) + 0.5) / count
        points.append(a + s[:, None] * (b - a))
        directions.append(np.repeat(((b - a) / length)[None], count, axis=0))
    if not points:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.concatenate(points), np.concatenate(directions)


def _covered(polyline: FloatArray, others: list[FloatArray], grasp_pixel: FloatArray) -> float:
    """Fraction of a polyline's length outside the grasp zone lying within 5 px and
    10 degrees of another polyline (1 when none of it is outside)."""
    points, directions = polyline_samples(polyline)
    keep = _outside(points, grasp_pixel)
    points, directions = points[keep], directions[keep]
    if not len(points):
        return 1.0
    covered = np.zeros(len(points), dtype=bool)
    for other in others:
        covered |= aligned_distance(points, directions, other) <= EDGE_DISTANCE_PX
    return float(covered.mean())


def aligned_distance(
    points: FloatArray, directions: FloatArray, polyline: FloatArray
) -> FloatArray:
    """Per sample (point and unit direction), the distance to the nearest segment of a
    polyline running within 10 degrees of it; infinite when none does."""
    best = np.full(len(points), np.inf)
    cos_limit = np.cos(np.radians(EDGE_ANGLE_DEG))
    for a, b in itertools.pairwise(polyline):
        ab = b - a
        length2 = float(ab @ ab)
        if length2 < 1e-12:
            continue
        t = np.clip((points - a) @ ab / length2, 0.0, 1.0)
        distance = np.linalg.norm(points - (a + t[:, None] * ab), axis=1)
        aligned = np.abs(directions @ (ab / np.sqrt(length2))) >= cos_limit
        best = np.where(aligned, np.minimum(best, distance), best)
    return best


def _best_truth(
    polyline: FloatArray, edges: tuple[EdgeTruth, ...], grasp_pixel: FloatArray
) -> EdgeTruth:
    return max(edges, key=lambda e: _covered(polyline, [e.pixels], grasp_pixel))


def _ratio(numerator: int, denominator: int) -> float:
    return round(numerator / denominator, 4) if denominator else 1.0
