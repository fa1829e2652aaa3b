"""Where gripper B should take the towel next, from the unfolded mapping.

The target is the visible, pinchable point closest, on the unfolded towel,
to either corner next to the held one: the corner itself when it is in view.
Pinchable means on an outline edge (a fold has no free border to close the
fingers on), clear of gripper A and of the image border. When even the best
such point is far from both corners, the corners are hidden, and a regrasp is
proposed instead: take the lowest point, the opposite corner, whose place on
the towel is known for certain; hung from it, the folds at the old grasp point
hang free and open, so a corner next to it can come into view.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from unfold_towel.geometry import FloatArray, project_onto_polyline, values_along_polyline
from unfold_towel.perception.corners import (
    BORDER_PX,
    GRIPPER_CLEARANCE_M,
    OPPOSITE_CLEARANCE_M,
)
from unfold_towel.perception.features import EdgeKind
from unfold_towel.topology.analysis import Analysis
from unfold_towel.topology.configuration import FOLD, Configuration
from unfold_towel.topology.graph import HIDDEN

SAMPLE_PX = 3.0
NEAR_CORNER_FRACTION = 0.15
"""A target farther than this fraction of the upper side (at least 5 cm) from both corners
next to the held one means neither is in view: a regrasp is proposed."""
NEAR_CORNER_MIN_M = 0.05
AGREE_M = 0.03
"""Two configurations agree on a target when their targets lie this close in 3D."""


@dataclass(frozen=True)
class GraspTarget:
    pixel: tuple[float, float]
    point_camera_m: tuple[float, float, float]
    approach: tuple[float, float, float]
    """Unit vector in the camera frame along which the fingers close in: against the
    surface normal, which faces the camera."""
    towel_coords_m: tuple[float, float]
    corner: str
    """The corner it is nearest: "upper" at (width, 0) or "left" at (0, height)."""
    distance_to_corner_m: float
    confidence: float
    """Edge confidence times the share of the ranked configurations that agree on it."""
    edge: int


@dataclass(frozen=True)
class Regrasp:
    pixel: tuple[float, float]
    point_camera_m: tuple[float, float, float]
    towel_coords_m: tuple[float, float]
    reason: str


@dataclass(frozen=True)
class _Candidate:
    pixel: FloatArray
    point: FloatArray
    towel: FloatArray
    layer: int
    edge: int


@dataclass(frozen=True)
class _Pool:
    """Candidate points as arrays: (n, 2) pixels, (n, 3) points, (n, 2) towel coordinates,
    (n,) layer and edge of each."""

    pixels: FloatArray
    points: FloatArray
    towel: FloatArray
    layers: npt.NDArray[np.int64]
    edges: npt.NDArray[np.int64]

    def __getitem__(self, k: int) -> _Candidate:
        return _Candidate(
            self.pixels[k], self.points[k], self.towel[k], int(self.layers[k]), int(self.edges[k])
        )


def plan_grasp(analysis: Analysis) -> tuple[GraspTarget | None, Regrasp | None]:
    """The target under the winning configuration, and a regrasp when it is not near a
    corner next to the held one (or there is no target at all)."""
    best = analysis.best
    chosen = _best_candidate(analysis, best)
    width, _ = best.size_m
    near = max(NEAR_CORNER_MIN_M, NEAR_CORNER_FRACTION * width)
    target = None
    if chosen is not None:
        candidate, corner, distance = chosen
        target = _target(analysis, candidate, corner, distance)
        if distance <= near:
            return target, None
    lowest = analysis.layers[analysis.diagonal_layer].lower
    why = (
        "no pinchable outline point is in view"
        if target is None
        else f"the nearest pinchable point is {target.distance_to_corner_m * 100:.0f} cm from "
        "a corner next to the held one on the unfolded towel"
    )
    regrasp = Regrasp(
        pixel=_pair(analysis.graph.pixels[lowest]),
        point_camera_m=_triple(analysis.graph.points_camera_m[lowest]),
        towel_coords_m=best.size_m,
        reason=f"{why}: take the lowest point (the opposite corner) and release the held one, "
        "so that the folds at the present grasp hang open",
    )
    return target, regrasp


def candidates(analysis: Analysis, configuration: Configuration) -> _Pool:
    """Points every few pixels along the outline edges the configuration labels as sides."""
    graph, features = analysis.graph, analysis.features
    grasp_point = graph.points_camera_m[graph.grasp]
    layer_of: dict[int, int] = {}
    for placement in configuration.placements:
        for link_index in analysis.layers[placement.layer].links:
            layer_of.setdefault(link_index, placement.layer)
    parts: list[tuple[FloatArray, FloatArray, FloatArray, int, int]] = []
    for link_index, layer in layer_of.items():
        link = graph.links[link_index]
        label = configuration.link_labels[link_index]
        if link.edge == HIDDEN or label in ("", FOLD):
            continue
        edge = features.edges[link.edge]
        if edge.kind is EdgeKind.FOLD:
            continue
        a, b = graph.pixels[link.upper], graph.pixels[link.lower]
        steps = max(int(np.linalg.norm(b - a) / SAMPLE_PX), 1)
        t = np.linspace(0.0, 1.0, steps + 1)[:, None]
        pixels = a + t * (b - a)
        plane = analysis.plane_xy[link.upper] + t * (
            analysis.plane_xy[link.lower] - analysis.plane_xy[link.upper]
        )
        towel = configuration.placements[layer].apply(plane)
        along, _ = project_onto_polyline(edge.pixels, pixels)
        points = values_along_polyline(edge.pixels, edge.points_camera_m, along)
        keep = pinchable(pixels, points, grasp_point, features.image_size)
        parts.append((pixels[keep], points[keep], towel[keep], layer, link.edge))
    counts = [len(p[0]) for p in parts]
    return _Pool(
        pixels=np.concatenate([p[0] for p in parts]) if parts else np.zeros((0, 2)),
        points=np.concatenate([p[1] for p in parts]) if parts else np.zeros((0, 3)),
        towel=np.concatenate([p[2] for p in parts]) if parts else np.zeros((0, 2)),
        layers=np.repeat([p[3] for p in parts], counts).astype(np.int64),
        edges=np.repeat([p[4] for p in parts], counts).astype(np.int64),
    )


def pinchable(
    pixels: FloatArray, points: FloatArray, grasp_point: FloatArray, image_size: tuple[int, int]
) -> npt.NDArray[np.bool_]:
    """Which points along an edge a gripper could take: clear of the image border, where
    the outline may be cut off, and of gripper A."""
    width, height = image_size
    keep: npt.NDArray[np.bool_] = (
        (pixels[:, 0] >= BORDER_PX)
        & (pixels[:, 0] <= width - 1 - BORDER_PX)
        & (pixels[:, 1] >= BORDER_PX)
        & (pixels[:, 1] <= height - 1 - BORDER_PX)
        & (np.linalg.norm(points - grasp_point, axis=1) >= GRIPPER_CLEARANCE_M)
    )
    return keep


def _best_candidate(
    analysis: Analysis, configuration: Configuration
) -> tuple[_Candidate, str, float] | None:
    pool = candidates(analysis, configuration)
    if not len(pool.towel):
        return None
    corner, distance = _corner_distances(pool, configuration)
    k = int(np.argmin(distance))
    return pool[k], str(corner[k]), float(distance[k])


def _corner_distances(
    pool: _Pool, configuration: Configuration
) -> tuple[npt.NDArray[np.str_], FloatArray]:
    """Each candidate's nearer corner next to the held one, and its distance on the towel."""
    width, height = configuration.size_m
    to_upper = np.hypot(pool.towel[:, 0] - width, pool.towel[:, 1])
    to_left = np.hypot(pool.towel[:, 0], pool.towel[:, 1] - height)
    return np.where(to_upper <= to_left, "upper", "left"), np.minimum(to_upper, to_left)


def ranked_targets(analysis: Analysis, count: int, apart_m: float = 0.04) -> list[GraspTarget]:
    """Up to ``count`` targets under the winning configuration, nearest a corner first,
    each ``apart_m`` in 3D from those before it: what the task falls back on when the
    first is out of the free arm's reach or its grasp misses."""
    best = analysis.best
    pool = candidates(analysis, best)
    if not len(pool.towel):
        return []
    corner, distance = _corner_distances(pool, best)
    lowest = analysis.graph.points_camera_m[analysis.layers[analysis.diagonal_layer].lower]
    chosen: list[GraspTarget] = []
    for k in np.argsort(distance, kind="stable"):
        candidate = pool[int(k)]
        # The lowest point is the opposite corner (the paper's premise): a mapping that
        # puts a neighbouring corner there contradicts it, so the point is not offered.
        if not np.all(np.isfinite(candidate.point)):
            continue  # an edge stretch without depth: nowhere to send the gripper
        if np.linalg.norm(candidate.point - lowest) < OPPOSITE_CLEARANCE_M:
            continue
        if any(np.linalg.norm(candidate.point - t.point_camera_m) < apart_m for t in chosen):
            continue
        chosen.append(_target(analysis, candidate, str(corner[k]), float(distance[k])))
        if len(chosen) == count:
            break
    return chosen


def _target(analysis: Analysis, candidate: _Candidate, corner: str, distance: float) -> GraspTarget:
    return GraspTarget(
        pixel=_pair(candidate.pixel),
        point_camera_m=_triple(candidate.point),
        approach=_triple(-_layer_normal(analysis, candidate.layer)),
        towel_coords_m=_pair(candidate.towel),
        corner=corner,
        distance_to_corner_m=distance,
        confidence=_confidence(analysis, candidate),
        edge=candidate.edge,
    )


def _confidence(analysis: Analysis, chosen: _Candidate) -> float:
    scores = np.array([c.score for c in analysis.configurations])
    weights = np.exp(scores - scores.max())
    weights /= weights.sum()
    agree = 0.0
    for weight, configuration in zip(weights, analysis.configurations, strict=True):
        other = _best_candidate(analysis, configuration)
        if other is not None and np.linalg.norm(other[0].point - chosen.point) <= AGREE_M:
            agree += float(weight)
    return float(analysis.features.edges[chosen.edge].confidence * agree)


def _layer_normal(analysis: Analysis, layer: int) -> FloatArray:
    """Unit normal of a layer's corners' best-fit plane, facing the camera."""
    points = analysis.graph.points_camera_m[list(analysis.layers[layer].nodes)]
    _, _, vt = np.linalg.svd(points - points.mean(axis=0))
    normal: FloatArray = vt[-1]
    return -normal if normal @ points.mean(axis=0) > 0.0 else normal


def _pair(values: FloatArray | tuple[float, float]) -> tuple[float, float]:
    return (float(values[0]), float(values[1]))


def _triple(values: FloatArray) -> tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))
