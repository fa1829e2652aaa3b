"""Ground-truth features and edge labels of a simulated frame, for judging topology.

Topology is scored twice: on features built here from the renderer's true
edges (the paper's hand-supplied features) and on perception's. Only the
benchmark and the tests use this module; the pipeline never does.
"""

from __future__ import annotations

import itertools

import numpy as np
from unfold_towel.geometry import FloatArray, point_polyline_distance
from unfold_towel.perception.assembly import classify
from unfold_towel.perception.features import Edge, EdgeKind, Junction, TowelFeatures
from unfold_towel.perception.params import PerceptionParams
from unfold_towel.robots.sim.truth import EdgeTruth, FrameTruth

DOWN = np.array([0.0, 1.0])
CLASS_TOLERANCE_DEG = PerceptionParams().class_tolerance_deg
GRASP_ZONE_PX = 16.0
"""True edges starting this close to the gripper's pixel run up to the grasp point."""
JUNCTION_PX = 4.0
ON_SIDE_M = 0.01
"""A true edge lies on a side of the towel when both its ends are this close to it."""
THIN_FOLD_M = 0.025
SILHOUETTE_PROBE_PX = 3.0
"""An edge is on the silhouette when, this far to one side of most of it, there is no towel."""


def truth_features(
    truth: FrameTruth,
    grasp_pixel: FloatArray,
    grasp_point_camera_m: FloatArray,
    size: tuple[int, int],
) -> TowelFeatures:
    """The true visible edges and junctions, in perception's form (upper end first)."""
    grasp = np.asarray(grasp_pixel, dtype=np.float64)
    edges = []
    for true in truth.edges:
        pixels, points = true.pixels, true.points_in_camera
        if pixels[0, 1] > pixels[-1, 1]:
            pixels, points = pixels[::-1], points[::-1]
        if np.linalg.norm(pixels[-1] - grasp) <= GRASP_ZONE_PX:
            continue  # all of it under the fingers
        edges.append(
            Edge(
                pixels=pixels,
                points_camera_m=points,
                edge_class=classify(pixels[-1] - pixels[0], DOWN, CLASS_TOLERANCE_DEG),
                kind=EdgeKind.FOLD if true.kind == "fold" else EdgeKind.OUTLINE,
                silhouette=_on_silhouette(pixels, truth.towel_mask),
                confidence=1.0,
                reaches_grasp=bool(np.linalg.norm(pixels[0] - grasp) <= GRASP_ZONE_PX),
            )
        )
    junctions = []
    for pixel in truth.junctions:
        if np.linalg.norm(pixel - grasp) <= GRASP_ZONE_PX:
            continue  # the grasp point, which edges reach on their own
        incident = tuple(
            i
            for i, e in enumerate(edges)
            if point_polyline_distance(pixel, e.pixels) <= JUNCTION_PX
        )
        if len(incident) < 2:
            continue
        point = _nearest_point(pixel, [edges[i] for i in incident])
        junctions.append(
            Junction(
                pixel=(float(pixel[0]), float(pixel[1])),
                point_camera_m=(float(point[0]), float(point[1]), float(point[2])),
                edges=incident,
            )
        )
    g = np.asarray(grasp_point_camera_m, dtype=np.float64)
    return TowelFeatures(
        edges=tuple(edges),
        junctions=tuple(junctions),
        grasp_pixel=(float(grasp[0]), float(grasp[1])),
        grasp_point_camera_m=(float(g[0]), float(g[1]), float(g[2])),
        image_size=size,
        towel_pixels=int(truth.towel_mask.sum()),
    )


def _on_silhouette(pixels: FloatArray, mask: np.ndarray) -> bool:
    h, w = mask.shape
    beside = []
    for a, b in itertools.pairwise(pixels):
        length = float(np.linalg.norm(b - a))
        if length < 1e-9:
            continue
        normal = np.array([a[1] - b[1], b[0] - a[0]]) / length
        for t in np.arange(0.5, length, 2.0) / length:
            p = a + t * (b - a)
            sides = []
            for sign in (1.0, -1.0):
                u, v = np.round(p + sign * SILHOUETTE_PROBE_PX * normal).astype(int)
                sides.append(0 <= u < w and 0 <= v < h and bool(mask[v, u]))
            beside.append(not all(sides))
    return bool(beside) and float(np.mean(beside)) >= 0.5


def canonical_towel(truth: FrameTruth) -> tuple[FloatArray, tuple[float, float]]:
    """(2, 2) matrix from the towel's (a, b) to topology's frame (x along the shorter side
    at the held corner), and the towel's (width, height) in that frame."""
    w, h = truth.towel_size_m
    if w <= h:
        return np.eye(2), (w, h)
    return np.array([[0.0, 1.0], [1.0, 0.0]]), (h, w)


def true_labels(edge: EdgeTruth, truth: FrameTruth) -> frozenset[str]:
    """The labels a true edge may be given: its own, and for a fold that runs within
    2.5 cm of a side (a strip narrower than a finger folded over), that side too."""
    label = true_label(edge, truth)
    if label != "fold":
        return frozenset({label})
    side, distance = _nearest_side(edge, truth)
    return frozenset({label, side}) if distance <= THIN_FOLD_M else frozenset({label})


def true_label(edge: EdgeTruth, truth: FrameTruth) -> str:
    """The side of the unfolded towel a true edge lies on, or "fold"."""
    side, distance = _nearest_side(edge, truth)
    return side if distance <= ON_SIDE_M else "fold"


def _nearest_side(edge: EdgeTruth, truth: FrameTruth) -> tuple[str, float]:
    """The side both ends of a true edge lie nearest, and how far the farther end is."""
    swap, (width, height) = canonical_towel(truth)
    ends = edge.towel_ab[[0, -1]] @ swap.T
    distance = {
        "upper": np.abs(ends[:, 1]),
        "left": np.abs(ends[:, 0]),
        "right": np.abs(ends[:, 0] - width),
        "lower": np.abs(ends[:, 1] - height),
    }
    side = min(distance, key=lambda s: float(distance[s].max()))
    return side, float(distance[side].max())


def _nearest_point(pixel: FloatArray, edges: list[Edge]) -> FloatArray:
    best, best_d = edges[0].points_camera_m[0], np.inf
    for edge in edges:
        d = np.linalg.norm(edge.pixels - pixel, axis=1)
        k = int(np.argmin(d))
        if d[k] < best_d:
            best, best_d = edge.points_camera_m[k], d[k]
    return np.asarray(best, dtype=np.float64)
