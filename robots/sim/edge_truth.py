"""True edges and junctions of a rendered towel, from its per-pixel towel coordinates.

For physics frames there are no flat pieces to trace, but the renderer knows
which point of the towel each pixel shows. A visible edge is where that map
breaks: against what lies behind the towel (the silhouette), or between two
layers, where neighbouring pixels show points far apart on the towel. An
edge pixel showing the towel's own border is outline, any other is a fold.
Chains of edge pixels become polylines split at corners, as perception's
edges are straight or gently bent stretches.
"""

from __future__ import annotations

from collections import deque

import cv2
import numpy as np
import numpy.typing as npt
from unfold_towel.geometry import CameraIntrinsics, FloatArray, point_polyline_distance
from unfold_towel.robots.sim.depth_camera import IdealView
from unfold_towel.robots.sim.truth import EdgeTruth

LAYER_JUMP_M = 0.05
"""Neighbouring pixels whose towel points lie farther apart than this show two layers."""
BORDER_WITHIN_SPACINGS = 0.6
"""A pixel this close to the towel's border (in grid spacings) shows the border."""
SIMPLIFY_PX = 1.5
CORNER_DEG = 30.0
MIN_CHAIN_PX = 3
JUNCTION_RADIUS_PX = 3.0


def rendered_edges(
    view: IdealView,
    towel_size_m: tuple[float, float],
    spacing_m: float,
    intrinsics: CameraIntrinsics,
) -> list[EdgeTruth]:
    ab = view.towel_ab
    towel = np.isfinite(ab[..., 0])
    depth = np.where(np.isfinite(view.depth_m), view.depth_m, np.inf)
    edge = np.zeros(towel.shape, dtype=bool)
    for dv, du in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        q_towel = _shifted(towel, dv, du, False)
        q_depth = _shifted(depth, dv, du, np.inf)
        q_ab = _shifted(ab, dv, du, np.nan)
        # Silhouette: the neighbour shows something farther, or nothing.
        edge |= towel & ~q_towel & (q_depth > depth)
        # A layer border: the neighbour shows a far-away point of the towel, behind.
        far_apart = np.linalg.norm(np.nan_to_num(q_ab - ab, nan=0.0), axis=-1) > LAYER_JUMP_M
        edge |= towel & q_towel & far_apart & (q_depth > depth)
    w, h = towel_size_m
    to_border = np.minimum.reduce(
        [np.abs(ab[..., 0]), np.abs(ab[..., 0] - w), np.abs(ab[..., 1]), np.abs(ab[..., 1] - h)]
    )
    outline = edge & (to_border <= BORDER_WITHIN_SPACINGS * spacing_m)
    edges: list[EdgeTruth] = []
    for kind, mask in (("outline", outline), ("fold", edge & ~outline)):
        count, labels = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
        for label in range(1, count):
            path = _longest_path(np.argwhere(labels == label))
            if len(path) < MIN_CHAIN_PX:
                continue
            for piece in _straight_pieces(path[:, ::-1].astype(float)):
                rows, cols = np.round(piece[:, 1]).astype(int), np.round(piece[:, 0]).astype(int)
                z = depth[rows, cols]
                edges.append(
                    EdgeTruth(
                        kind=kind,
                        pixels=piece,
                        points_in_camera=intrinsics.deproject(piece, z),
                        towel_ab=ab[rows, cols].astype(np.float64),
                        layer=-1,
                    )
                )
    return edges


def _shifted(image: npt.NDArray[np.generic], dv: int, du: int, fill: object) -> np.ndarray:
    """image[v + dv, u + du], with ``fill`` beyond the border."""
    result = np.full_like(image, fill)
    h, w = image.shape[:2]
    result[max(-dv, 0) : h - max(dv, 0), max(-du, 0) : w - max(du, 0)] = image[
        max(dv, 0) : h - max(-dv, 0), max(du, 0) : w - max(-du, 0)
    ]
    return result


def _longest_path(pixels: np.ndarray) -> np.ndarray:
    """The longest shortest path through a thin chain of pixels: BFS twice."""
    index = {(int(r), int(c)): i for i, (r, c) in enumerate(pixels)}

    def bfs(start: int) -> tuple[int, list[int]]:
        parent = {start: -1}
        queue = deque([start])
        last = start
        while queue:
            i = queue.popleft()
            last = i
            r, c = pixels[i]
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    j = index.get((int(r) + dr, int(c) + dc))
                    if j is not None and j not in parent:
                        parent[j] = i
                        queue.append(j)
        path = []
        while last != -1:
            path.append(last)
            last = parent[last]
        return path[0], path

    far, _ = bfs(0)
    _, path = bfs(far)
    return pixels[path]


def _straight_pieces(path: FloatArray) -> list[FloatArray]:
    """The chain simplified, then cut where it turns by more than a corner's angle."""
    simple = cv2.approxPolyDP(path.astype(np.float32).reshape(-1, 1, 2), SIMPLIFY_PX, False)
    vertices = simple.reshape(-1, 2).astype(float)
    pieces: list[list[FloatArray]] = [[vertices[0]]]
    for k in range(1, len(vertices)):
        pieces[-1].append(vertices[k])
        if k + 1 < len(vertices):
            a, b = vertices[k] - vertices[k - 1], vertices[k + 1] - vertices[k]
            cos = float(a @ b) / max(float(np.linalg.norm(a) * np.linalg.norm(b)), 1e-9)
            if np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))) > CORNER_DEG:
                pieces.append([vertices[k]])
    return [np.array(p) for p in pieces if len(p) >= 2]


def edge_junctions(edges: list[EdgeTruth]) -> FloatArray:
    """Ends of edges that meet another edge, merged when close."""
    ends: list[FloatArray] = []
    for i, e in enumerate(edges):
        for end in e.pixels[[0, -1]]:
            if any(
                j != i and point_polyline_distance(end, o.pixels) <= JUNCTION_RADIUS_PX
                for j, o in enumerate(edges)
            ):
                ends.append(end)
    merged: list[list[FloatArray]] = []
    for end in ends:
        for group in merged:
            if np.linalg.norm(np.mean(group, axis=0) - end) <= 2 * JUNCTION_RADIUS_PX:
                group.append(end)
                break
        else:
            merged.append([end])
    return np.array([np.mean(g, axis=0) for g in merged]).reshape(-1, 2)
