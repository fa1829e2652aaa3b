"""``unfold-towel bench topology``: configurations, labels and grasp targets against truth.

Each frame is analysed twice: from features built out of the renderer's
true edges (the paper's hand-supplied features) and from perception's. A
configuration is correct when every true edge that perception's benchmark
asks for is covered by edges carrying its true label (the side of the
unfolded towel it lies on, or fold). Towels within 6% of square are judged up
to the swap of the upper side with the left one, which no measurement of a
square can tell apart (the paper's omega test ties there too).

The grasp target is scored on the unfolded towel: its distance to the nearer
corner next to the held one, less the same for the best visible pinchable
point (the oracle, from the true edges, under the same rules of clearance).
Three baselines pick from the true outline in the same frames.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import asdict, dataclass, field

import cv2
import numpy as np
from unfold_towel.configs.cell import CellConfig
from unfold_towel.errors import PerceptionError, TopologyError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray, project_onto_polyline, values_along_polyline
from unfold_towel.perception.corners import (
    GRIPPER_CLEARANCE_M,
    GROUPS,
    corner_candidates,
)
from unfold_towel.perception.detect import detect
from unfold_towel.perception.features import EdgeKind, TowelFeatures
from unfold_towel.robots.sim.backend import NEIGHBOUR_WITHIN_M
from unfold_towel.robots.sim.sources import simulated_frame
from unfold_towel.robots.sim.truth import EdgeTruth, FrameTruth
from unfold_towel.tasks.drawn_features import fan_features, flapped_features
from unfold_towel.tasks.hold import grasp_from_cell
from unfold_towel.tasks.infer import gravity_in_camera
from unfold_towel.tasks.perception_bench import (
    EDGE_DISTANCE_PX,
    GRASP_ZONE_PX,
    aligned_distance,
    polyline_samples,
    wanted_edges,
)
from unfold_towel.tasks.truth_features import canonical_towel, true_labels, truth_features
from unfold_towel.topology.analysis import Analysis, analyse
from unfold_towel.topology.grasp import pinchable
from unfold_towel.topology.result import TopologyResult, infer_topology
from unfold_towel.topology.surface import TRUSTED_COVERAGE, layer_coverage, towel_coordinates

NEAR_SQUARE = 1.06
SWAPPED = {"upper": "left", "left": "upper", "right": "lower", "lower": "right", "fold": "fold"}
COVERED_FRACTION = 0.7
OUT_OF_VIEW_PX = 6
BASELINES = ("lowest_point", "highest_outline", "random_outline", "widest_outline")


@dataclass(frozen=True)
class TopologyBench:
    source: str
    frames: int
    frames_out_of_view: int
    """Towels reaching the image border: their lowest point may be cut off, so the
    diagonal is unknown to any method; left out of every figure below."""
    config_correct_gt_features: float
    config_correct_detected_features: float
    ties: int
    """Frames (detected features) whose winner tied with a runner-up that labels otherwise."""
    grasp_excess_cm_median: float
    grasp_excess_cm_p90: float
    grasp_frames: int
    """Frames with a grasp target to score (detected features)."""
    regrasp_proposed: int
    towel_coords_error_cm_median: float
    """Per-pixel towel coordinates (detected features) against the truth."""
    median_ms: float
    """Topology alone, per frame, on detected features."""
    widest_detected_excess_cm_median: float
    widest_detected_excess_cm_p90: float
    """The same for ``widest_outline`` picked from perception's silhouette instead of the
    true outline, in the frames with a grasp target."""
    within_5cm_rate: dict[str, float]
    """In the frames with a grasp target, how often each pick lies within 5 cm of a
    neighbouring corner on the towel, where the judge counts that corner held; for the
    oracle, how often such a point is in view and pinchable at all; ``corner_in_view`` is
    perception's most corner-like vertex, ``task_first`` what the task tries first; for
    ``any_detected_junction`` and ``any_silhouette_vertex``, how often the nearest of
    perception's silhouette junctions, of the segmented outline's convex corners, or of
    all the corners in view, is: what a picker of corners could reach at best."""
    corner_groups: dict[str, dict[str, int]]
    """In the frames with a grasp target, every corner in view by the group its order
    puts it in (``CornerCandidate.group``): how many, and how many lie within 5 cm of a
    neighbouring corner. What the order rests on, to be read on frames it was not
    shaped on."""
    mapping_trusted_rate: float
    """In the frames with a grasp target, how often the layers matched the segmented towel
    well enough (``TRUSTED_COVERAGE``) for the task to take the mapping's target first;
    elsewhere it takes the corner in view first (``task_first`` above)."""
    twelve_layers_ms: float
    """Median analysis time of a drawn towel with 12 layers, each placed by its folding
    axis (11 flaps folded over its outline)."""
    twelve_open_layers_ms: float
    """The same for 12 layers that no folding axis places, every one open to choice: the
    enumeration's worst case, where it stops at its bound (search_complete false)."""
    one_layer_ms: float
    """The same for a towel of one layer: the fixed cost, timed in the same run so that
    the two figures above can be read against this machine's speed at the time."""
    failed_gt: int
    failed_detected: int
    baselines: dict[str, dict[str, float]] = field(default_factory=dict)

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def run_topology_bench(cell: CellConfig, source: str, count: int, seed: int) -> TopologyBench:
    rng = np.random.default_rng(seed)
    correct_gt = correct_detected = judged = out_of_view = ties = regrasps = 0
    failed_gt = failed_detected = trusted = 0
    excess: list[float] = []
    widest_excess: list[float] = []
    near: dict[str, int] = {}
    groups = {name: {"candidates": 0, "within_5cm": 0} for name in GROUPS}
    baseline_excess: dict[str, list[float]] = {name: [] for name in BASELINES}
    coords_error: list[float] = []
    times: list[float] = []
    for k in range(count):
        simulated = simulated_frame(cell, source, seed + k)
        frame, truth = simulated.frame, simulated.truth
        if _out_of_view(truth):
            out_of_view += 1
            continue
        judged += 1
        pixel, point = grasp_from_cell(cell, frame.camera_in_base)
        gravity = gravity_in_camera(frame)
        size = (frame.intrinsics.width_in_pixels, frame.intrinsics.height_in_pixels)
        given = truth_features(truth, pixel, point, size)
        try:
            correct_gt += configuration_correct(infer_topology(given, gravity).analysis, truth)
        except TopologyError:
            failed_gt += 1
        try:
            detected, segmentation = detect(frame, (float(pixel[0]), float(pixel[1])), point)
            start = time.perf_counter()
            result = infer_topology(detected, gravity)
            times.append((time.perf_counter() - start) * 1000.0)
        except (PerceptionError, TopologyError):
            failed_detected += 1
            continue
        correct_detected += configuration_correct(result.analysis, truth)
        ties += result.analysis.tied
        regrasps += result.regrasp is not None
        coords_error.append(_coords_error_cm(result, frame, truth))
        pool = _pinchable(truth, point)
        if not len(pool[0]):
            continue
        oracle = float(pool[1].min())
        choices = _baseline_choices(truth, pool, pixel, rng)
        for name, choice in choices.items():
            baseline_excess[name].append(100.0 * (choice - oracle))
        if result.grasp is not None:
            ours = corner_distance(truth, result.grasp.pixel)
            widest = _widest_detected(detected, gravity, point)
            wide = ours if widest is None else corner_distance(truth, widest)
            excess.append(100.0 * (ours - oracle))
            widest_excess.append(100.0 * (wide - oracle))
            corners = corner_candidates(frame, segmentation)
            corner_distances = [corner_distance(truth, c.pixel) for c in corners]
            corner = corner_distances[0] if corners else np.inf
            for candidate, distance in zip(corners, corner_distances, strict=True):
                group = groups[candidate.group]
                group["candidates"] += 1
                group["within_5cm"] += distance <= NEIGHBOUR_WITHIN_M
            mapped = layer_coverage(result.analysis, segmentation.mask) >= TRUSTED_COVERAGE
            trusted += mapped
            # The task's first pick: the mapping's target where its layers account for the
            # towel, otherwise the most corner-like corner in view.
            first = ours if mapped or not corners else corner
            picks = {
                "oracle": oracle,
                "topology": ours,
                "corner_in_view": corner,
                "task_first": first,
                "widest_detected": wide,
                **choices,
            }
            # Ceilings for a picker of corners: the nearest of all the candidates it has.
            for name, pixels in (
                ("any_detected_junction", _junction_pixels(detected, point)),
                ("any_silhouette_vertex", _silhouette_vertices(frame, segmentation.mask, pixel)),
            ):
                picks[name] = min((corner_distance(truth, p) for p in pixels), default=np.inf)
            picks["any_corner_in_view"] = min(corner_distances, default=np.inf)
            for name, distance in picks.items():
                near[name] = near.get(name, 0) + (distance <= NEIGHBOUR_WITHIN_M)
    return TopologyBench(
        source=source,
        frames=count,
        frames_out_of_view=out_of_view,
        config_correct_gt_features=_ratio(correct_gt, judged),
        config_correct_detected_features=_ratio(correct_detected, judged),
        ties=ties,
        grasp_excess_cm_median=_quantile(excess, 0.5),
        grasp_excess_cm_p90=_quantile(excess, 0.9),
        grasp_frames=len(excess),
        widest_detected_excess_cm_median=_quantile(widest_excess, 0.5),
        widest_detected_excess_cm_p90=_quantile(widest_excess, 0.9),
        within_5cm_rate={name: _ratio(n, len(excess)) for name, n in near.items()},
        corner_groups=groups,
        mapping_trusted_rate=_ratio(trusted, len(excess)),
        regrasp_proposed=regrasps,
        towel_coords_error_cm_median=_quantile(coords_error, 0.5),
        median_ms=round(statistics.median(times), 3) if times else 0.0,
        twelve_layers_ms=analysis_ms(flapped_features(12)),
        twelve_open_layers_ms=analysis_ms(fan_features(12)),
        one_layer_ms=analysis_ms(fan_features(1)),
        failed_gt=failed_gt,
        failed_detected=failed_detected,
        baselines={
            name: {
                "grasp_excess_cm_median": _quantile(values, 0.5),
                "grasp_excess_cm_p90": _quantile(values, 0.9),
            }
            for name, values in baseline_excess.items()
        },
    )


def configuration_correct(analysis: Analysis, truth: FrameTruth) -> bool:
    """Every true edge asked for is covered by analysed edges with its true label."""
    features = analysis.features
    grasp = np.asarray(features.grasp_pixel, dtype=np.float64)
    labels = analysis.edge_labels(analysis.best)
    wanted = wanted_edges(truth, grasp)
    got = [_covering_label(edge, features, labels, grasp) for edge in wanted]
    want = [true_labels(edge, truth) for edge in wanted]
    if all(g in w for g, w in zip(got, want, strict=True)):
        return True
    w, h = truth.towel_size_m
    return max(w, h) / min(w, h) < NEAR_SQUARE and all(
        SWAPPED.get(g, g) in w for g, w in zip(got, want, strict=True)
    )


def _covering_label(
    edge: EdgeTruth, features: TowelFeatures, labels: dict[int, str], grasp: FloatArray
) -> str:
    """The label the analysed edges give most of a true edge, "missing" when under 70%
    of it is covered (within 5 px and 10 degrees, as perception's benchmark matches)."""
    points, directions = polyline_samples(edge.pixels)
    keep = np.linalg.norm(points - grasp, axis=1) > GRASP_ZONE_PX
    points, directions = points[keep], directions[keep]
    if not len(points):
        return "missing"
    votes = np.full(len(points), -1)
    nearest = np.full(len(points), np.inf)
    for index, detected in enumerate(features.edges):
        if index not in labels:
            continue
        distance = aligned_distance(points, directions, detected.pixels)
        better = (distance <= EDGE_DISTANCE_PX) & (distance < nearest)
        votes[better], nearest[better] = index, distance[better]
    covered = votes >= 0
    if covered.mean() < COVERED_FRACTION:
        return "missing"
    names, counts = np.unique([labels[int(i)] for i in votes[covered]], return_counts=True)
    return str(names[int(np.argmax(counts))])


def _out_of_view(truth: FrameTruth) -> bool:
    mask = truth.towel_mask
    b = OUT_OF_VIEW_PX
    return bool(mask[:b].any() or mask[-b:].any() or mask[:, :b].any() or mask[:, -b:].any())


def _pinchable(
    truth: FrameTruth, grasp_point: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Points every pixel along the true visible outline, clear of gripper A and of the
    border: (pixels, distance to the nearer corner next to the held one, 3D points)."""
    height, width = truth.towel_ab.shape[:2]
    w, h = truth.towel_size_m
    corners = np.array([[w, 0.0], [0.0, h]])
    pixels, distances, points = [], [], []
    for edge in truth.edges:
        if edge.kind != "outline":
            continue
        samples, _ = polyline_samples(edge.pixels)
        if not len(samples):
            continue
        along, _ = project_onto_polyline(edge.pixels, samples)
        ab = values_along_polyline(edge.pixels, edge.towel_ab, along)
        xyz = values_along_polyline(edge.pixels, edge.points_in_camera, along)
        inside = pinchable(samples, xyz, grasp_point, (width, height))
        d = np.min(np.linalg.norm(ab[:, None, :] - corners[None], axis=2), axis=1)
        pixels.append(samples[inside])
        distances.append(d[inside])
        points.append(xyz[inside])
    if not pixels:
        return np.zeros((0, 2)), np.zeros(0), np.zeros((0, 3))
    return np.concatenate(pixels), np.concatenate(distances), np.concatenate(points)


def _baseline_choices(
    truth: FrameTruth,
    pool: tuple[FloatArray, FloatArray, FloatArray],
    grasp_pixel: FloatArray,
    rng: np.random.Generator,
) -> dict[str, float]:
    """Each baseline's pick, as its distance to the nearer corner next to the held one.

    ``widest_outline`` is the outline point farthest to the side of the grasp pixel: a
    rectangle hanging free from a corner hangs its diagonal plumb and its two
    neighbouring corners out at its widest, however it is folded elsewhere."""
    pixels, distances, _ = pool
    rows, cols = np.nonzero(truth.towel_mask)
    lowest = int(np.argmax(rows))
    return {
        "lowest_point": corner_distance(truth, (float(cols[lowest]), float(rows[lowest]))),
        "highest_outline": float(distances[int(np.argmin(pixels[:, 1]))]),
        "random_outline": float(distances[int(rng.integers(len(distances)))]),
        "widest_outline": float(distances[int(np.argmax(np.abs(pixels[:, 0] - grasp_pixel[0])))]),
    }


def _widest_detected(
    features: TowelFeatures, gravity: FloatArray, grasp_point: FloatArray
) -> tuple[float, float] | None:
    """``widest_outline`` on perception's features: the detected silhouette's point
    farthest across gravity and the view from the grasp point, clear of gripper A and the
    image border (None without one)."""
    across = np.cross(gravity, [0.0, 0.0, 1.0])
    best, pick = 0.0, None
    for edge in features.edges:
        if not edge.silhouette or edge.kind is EdgeKind.FOLD:
            continue
        samples, _ = polyline_samples(edge.pixels)
        if not len(samples):
            continue
        along, _ = project_onto_polyline(edge.pixels, samples)
        xyz = values_along_polyline(edge.pixels, edge.points_camera_m, along)
        offset = np.abs((xyz - grasp_point) @ across) / np.linalg.norm(across)
        usable = np.all(np.isfinite(xyz), axis=1) & pinchable(
            samples, xyz, grasp_point, features.image_size
        )
        offset = np.where(usable, offset, -np.inf)
        if offset.max() > best:
            k = int(np.argmax(offset))
            best, pick = float(offset[k]), (float(samples[k, 0]), float(samples[k, 1]))
    return pick


def _junction_pixels(features: TowelFeatures, grasp_point: FloatArray) -> list[tuple[float, float]]:
    """Detected junctions where two silhouette edges meet, clear of gripper A, but for
    the lowest (the opposite corner)."""
    corners = [
        j
        for j in features.junctions
        if sum(features.edges[e].silhouette for e in j.edges) >= 2
        and np.linalg.norm(np.asarray(j.point_camera_m) - grasp_point) >= GRIPPER_CLEARANCE_M
    ]
    if corners:
        corners.remove(max(corners, key=lambda j: j.pixel[1]))
    return [j.pixel for j in corners]


def _silhouette_vertices(
    frame: DepthFrame, mask: np.ndarray, grasp_pixel: FloatArray
) -> list[tuple[float, float]]:
    """Convex corners (at most 150 degrees) of the segmented silhouette's outline, drawn
    as a polygon to 1.5 cm, clear of gripper A (6 cm) and of the lowest vertex (8 cm)."""
    seen = frame.depth_m[mask & (frame.depth_m > 0)]
    if not seen.size:
        return []
    px_per_m = frame.intrinsics.fx_in_pixels / float(np.median(seen))
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return []
    outline = max(contours, key=cv2.contourArea).astype(np.float32)
    polygon = cv2.approxPolyDP(outline, 0.015 * px_per_m, True)[:, 0, :].astype(np.float64)
    before, after = np.roll(polygon, 1, axis=0), np.roll(polygon, -1, axis=0)
    a, b = before - polygon, after - polygon
    cosine = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    turn = (polygon - before)[:, 0] * (after - polygon)[:, 1] - (polygon - before)[:, 1] * (
        after - polygon
    )[:, 0]
    area = np.sum(before[:, 0] * polygon[:, 1] - polygon[:, 0] * before[:, 1])
    lowest = polygon[int(np.argmax(polygon[:, 1]))]
    keep = (
        (np.sign(turn) == np.sign(area))
        & (cosine >= np.cos(np.radians(150.0)))
        & (np.linalg.norm(polygon - grasp_pixel[:2], axis=1) >= GRIPPER_CLEARANCE_M * px_per_m)
        & (np.linalg.norm(polygon - lowest, axis=1) >= 0.08 * px_per_m)
    )
    return [(float(u), float(v)) for u, v in polygon[keep]]


def corner_distance(truth: FrameTruth, pixel: tuple[float, float]) -> float:
    """Distance on the towel from what a pixel shows to the nearer corner next to the held
    one; a pixel on an edge takes the nearest true edge point's towel coordinates."""
    p = np.asarray(pixel, dtype=np.float64)
    best, best_ab = np.inf, None
    for edge in truth.edges:
        samples, _ = polyline_samples(edge.pixels)
        if not len(samples):
            continue
        d = np.linalg.norm(samples - p, axis=1)
        k = int(np.argmin(d))
        if d[k] < best:
            best = float(d[k])
            along, _ = project_onto_polyline(edge.pixels, samples[k : k + 1])
            best_ab = values_along_polyline(edge.pixels, edge.towel_ab, along)[0]
    if best_ab is None or best > EDGE_DISTANCE_PX:
        u, v = round(float(p[0])), round(float(p[1]))
        window = truth.towel_ab[max(v - 3, 0) : v + 4, max(u - 3, 0) : u + 4].reshape(-1, 2)
        window = window[np.isfinite(window[:, 0])]
        if not len(window):
            return float(np.hypot(*truth.towel_size_m))
        best_ab = window.mean(axis=0)
    w, h = truth.towel_size_m
    return float(min(np.hypot(best_ab[0] - w, best_ab[1]), np.hypot(best_ab[0], best_ab[1] - h)))


def _coords_error_cm(result: TopologyResult, frame: DepthFrame, truth: FrameTruth) -> float:
    mask = truth.towel_mask & (frame.depth_m > 0)
    estimate = towel_coordinates(
        result.analysis, result.analysis.best, frame.points_camera_m(), mask
    )
    swap, (width, height) = canonical_towel(truth)
    true_xy = truth.towel_ab[mask].astype(np.float64) @ swap.T
    error = np.linalg.norm(estimate[mask] - true_xy, axis=1)
    if max(width, height) / min(width, height) < NEAR_SQUARE:
        error = np.minimum(error, np.linalg.norm(estimate[mask][:, ::-1] - true_xy, axis=1))
    return float(100.0 * np.median(error))


def analysis_ms(features: TowelFeatures) -> float:
    """Median of 20 analyses of one feature set."""
    times = []
    for _ in range(20):
        start = time.perf_counter()
        analyse(features)
        times.append((time.perf_counter() - start) * 1000.0)
    return round(statistics.median(times), 3)


def _quantile(values: list[float], q: float) -> float:
    return round(float(np.quantile(values, q)), 2) if values else float("nan")


def _ratio(numerator: int, denominator: int) -> float:
    return round(numerator / denominator, 4) if denominator else 1.0
