"""A fast geometric towel: flat layers folded from one rectangle, hung from a corner.

For perception and topology benchmarks that need thousands of frames a minute
with exact layers, edges and junctions, physics is too slow. This model hangs
the towel with its diagonal vertical from the held corner, folds flaps over
along lines through or near the grasp point (the seed paper's configuration)
and sometimes a side corner lower down, stacks the pieces a few millimetres
apart and bends the whole stack gently. Each piece keeps the affine map from
its plane to the unfolded towel, so every pixel's towel coordinates are exact.
Depth is traced per pixel analytically; the bend moves points along their
camera rays, so it changes depth but not where a point projects.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from unfold_towel.configs.cell import CellConfig
from unfold_towel.geometry import (
    CameraIntrinsics,
    FloatArray,
    HomogeneousMatrix,
    invert_pose,
    point_segment_distance,
    transform_points,
)
from unfold_towel.robots.sim.depth_camera import (
    IdealView,
    capture,
    composite,
    render_ideal,
    room_view,
)
from unfold_towel.robots.sim.edge_truth import edge_junctions
from unfold_towel.robots.sim.scene import Surface, gripper_mesh
from unfold_towel.robots.sim.towel import Corner, TowelSpec
from unfold_towel.robots.sim.truth import (
    EdgeTruth,
    FrameTruth,
    LayerTruth,
    SimulatedFrame,
    corner_truths,
    project_point,
)

MIN_PIECE_AREA_M2 = 2e-3
EDGE_SAMPLE_PX = 1.0


@dataclass(frozen=True)
class Piece:
    """A convex flat piece of towel in the hang plane (x across, y up, metres)."""

    polygon: FloatArray
    """(k, 2) counter-clockwise vertices in plane coordinates."""
    fold_edge: np.ndarray
    """(k,) whether edge i (vertex i to i+1) is a fold rather than the towel's outline."""
    plane_to_towel: FloatArray
    """(2, 3) affine map from plane coordinates to towel coordinates."""
    rank: int
    """Stacking order; higher is nearer the camera."""

    @property
    def area(self) -> float:
        return _signed_area(self.polygon)

    def towel_ab(self, points: FloatArray) -> FloatArray:
        result: FloatArray = points @ self.plane_to_towel[:, :2].T + self.plane_to_towel[:, 2]
        return result


def _clip(piece: Piece, point: FloatArray, normal: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """The part of a convex polygon where (p - point) . normal <= 0, with edge kinds."""
    poly, folds = piece.polygon, piece.fold_edge
    side = (poly - point) @ normal
    out: list[FloatArray] = []
    kinds: list[bool] = []
    k = len(poly)
    for i in range(k):
        j = (i + 1) % k
        a, b, sa, sb = poly[i], poly[j], side[i], side[j]
        if sa <= 0:
            out.append(a)
            kinds.append(bool(folds[i]))
        if (sa <= 0) != (sb <= 0):
            t = sa / (sa - sb)
            out.append(a + t * (b - a))
            # From the crossing, the polygon runs along the fold line if we are leaving.
            kinds.append(True if sa <= 0 else bool(folds[i]))
    return np.array(out).reshape(-1, 2), np.array(kinds, dtype=bool)


def fold(
    pieces: list[Piece], point: FloatArray, direction: FloatArray, front: bool
) -> tuple[list[Piece], list[Piece]]:
    """Fold everything left of the line (point, direction) over onto the right.

    Returns the pieces that stayed and those folded over, restacked in front of
    (or behind) everything in reverse order, as a real fold turns them over.
    """
    direction = direction / np.linalg.norm(direction)
    normal = np.array([-direction[1], direction[0]])  # points to the moving (left) side
    reflect = np.eye(2) - 2.0 * np.outer(normal, normal)
    offset = 2.0 * (point @ normal) * normal
    stay: list[Piece] = []
    moved: list[Piece] = []
    for piece in pieces:
        kept_poly, kept_kind = _clip(piece, point, normal)
        gone_poly, gone_kind = _clip(piece, point, -normal)
        if len(kept_poly) >= 3:
            stay.append(replace(piece, polygon=kept_poly, fold_edge=kept_kind))
        if len(gone_poly) >= 3:
            mirrored = gone_poly @ reflect.T + offset
            # p' = R p + o is an involution, so towel(p') = T(R p' + o).
            a = piece.plane_to_towel[:, :2]
            t = piece.plane_to_towel[:, 2]
            new_map = np.concatenate([a @ reflect, (a @ offset + t)[:, None]], axis=1)
            order = np.arange(len(mirrored))[::-1]
            kinds = np.roll(gone_kind[::-1], -1)
            moved.append(Piece(mirrored[order], kinds, new_map, piece.rank))
    stay = [p for p in stay if p.area >= MIN_PIECE_AREA_M2]
    moved = [p for p in moved if p.area >= MIN_PIECE_AREA_M2]
    top = max((p.rank for p in stay), default=0)
    bottom = min((p.rank for p in stay), default=0)
    moved.sort(key=lambda p: p.rank)
    restacked = []
    for i, piece in enumerate(reversed(moved) if front else moved):
        rank = top + 1 + i if front else bottom - len(moved) + i
        restacked.append(replace(piece, rank=rank))
    return stay, restacked


@dataclass(frozen=True)
class LayeredTowel:
    towel: TowelSpec
    pieces: tuple[Piece, ...]
    plane_in_base: HomogeneousMatrix
    """Hang plane: x across, y up, z towards the camera; origin at the grasp point."""
    gap_m: float
    bend: tuple[float, float, float]
    """Depth added along each ray: b0 x^2 + b1 sin(b2 y)."""


def random_layered_towel(cell: CellConfig, rng: np.random.Generator) -> LayeredTowel:
    towel = TowelSpec.random(rng)
    w, h = towel.width_m, towel.height_m
    diagonal = np.array([w, h]) / np.hypot(w, h)
    # Towel (a, b) to plane: the diagonal points straight down; mirrored half the time.
    mirror = 1.0 if rng.random() < 0.5 else -1.0
    to_plane = np.array([[-diagonal[1], diagonal[0]], [-diagonal[0], -diagonal[1]]])
    to_plane[0] *= mirror
    to_towel = np.linalg.inv(to_plane)
    rectangle = np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]]) @ to_plane.T
    if _signed_area(rectangle) < 0:
        rectangle = rectangle[::-1]
    pieces = [
        Piece(rectangle, np.zeros(4, bool), np.concatenate([to_towel, np.zeros((2, 1))], 1), 0)
    ]
    length = float(np.hypot(w, h))
    for _ in range(int(rng.choice(3, p=[0.25, 0.5, 0.25]))):
        # A flap from (near) the grasp point, folded over to one side.
        angle = rng.uniform(np.radians(10), np.radians(55)) * rng.choice([-1.0, 1.0])
        direction = np.array([np.sin(angle), -np.cos(angle)])
        start = rng.normal(0.0, 0.015, size=2)
        pieces = _fold_away_from_grasp(pieces, start, direction, bool(rng.random() < 0.6))
    if rng.random() < 0.35:
        # A side corner flopped over, lower down.
        outline = np.concatenate([p.polygon for p in pieces])
        tip = outline[np.argmax(outline[:, 0] * rng.choice([-1.0, 1.0]))]
        inward = -np.sign(tip[0]) * rng.uniform(0.05, 0.15) * length
        point = tip + np.array([inward, rng.uniform(-0.05, 0.05)])
        angle = rng.uniform(np.radians(-40), np.radians(40)) + np.pi / 2
        pieces = _fold_away_from_grasp(
            pieces, point, np.array([np.cos(angle), np.sin(angle)]), bool(rng.random() < 0.5)
        )
    camera = cell.camera.pose_in_base.matrix[:3, 3]
    grasp = cell.hold.tcp_in_base.matrix[:3, 3]
    toward = camera - grasp
    toward[2] = 0.0
    toward /= np.linalg.norm(toward)
    yaw, pitch = rng.uniform(-0.2, 0.2), rng.uniform(-0.12, 0.12)
    z_axis = _rotate(toward, np.array([0.0, 0.0, 1.0]), yaw)
    x_axis = np.cross(np.array([0.0, 0.0, 1.0]), z_axis)
    x_axis /= np.linalg.norm(x_axis)
    z_axis = _rotate(z_axis, x_axis, pitch)
    plane = np.eye(4)
    plane[:3, 0], plane[:3, 1], plane[:3, 2] = x_axis, np.cross(z_axis, x_axis), z_axis
    # Hang just below the grasp point: the top of the towel is inside the fingers.
    plane[:3, 3] = grasp
    bend = (rng.uniform(-0.15, 0.15), rng.uniform(0.0, 0.012), rng.uniform(2.0, 6.0))
    return LayeredTowel(towel, tuple(pieces), plane, float(rng.uniform(0.004, 0.01)), bend)


def _fold_away_from_grasp(
    pieces: list[Piece], point: FloatArray, direction: FloatArray, front: bool
) -> list[Piece]:
    """Fold the smaller side of the line over, unless that would carry the grasp point."""
    area = sum(p.area for p in pieces)
    best: tuple[float, list[Piece]] | None = None
    for d in (direction, -direction):
        normal = np.array([-d[1], d[0]])
        if (np.zeros(2) - point) @ normal > 0.0:
            continue  # the held corner would move
        stay, moved = fold(pieces, point, d, front)
        moved_area = sum(p.area for p in moved)
        if 0.0 < moved_area <= 0.45 * area and (best is None or moved_area < best[0]):
            best = (moved_area, stay + moved)
    return pieces if best is None else best[1]


def _rotate(v: FloatArray, axis: FloatArray, angle: float) -> FloatArray:
    axis = axis / np.linalg.norm(axis)
    result: FloatArray = (
        v * np.cos(angle)
        + np.cross(axis, v) * np.sin(angle)
        + axis * (axis @ v) * (1 - np.cos(angle))
    )
    return result


def _signed_area(polygon: FloatArray) -> float:
    x, y = polygon.T
    return float(0.5 * (x @ np.roll(y, -1) - y @ np.roll(x, -1)))


def _trace(
    layered: LayeredTowel,
    plane_in_camera: HomogeneousMatrix,
    intrinsics: CameraIntrinsics,
    background: IdealView,
) -> tuple[IdealView, np.ndarray]:
    """The towel in front of ``background``, and the index of the piece seen at each pixel.

    Pieces are traced front to back, each only where no nearer piece was found,
    straight into copies of the background: towels cover a small part of the
    image, so this is cheaper than rendering them apart and compositing.
    """
    h, w = intrinsics.height_in_pixels, intrinsics.width_in_pixels
    # float32 throughout: micrometres at these distances, half the memory traffic.
    ex, ey, normal, origin = (plane_in_camera[:3, i].astype(np.float32) for i in range(4))
    fx, fy = np.float32(intrinsics.fx_in_pixels), np.float32(intrinsics.fy_in_pixels)
    cx, cy = np.float32(intrinsics.cx_in_pixels), np.float32(intrinsics.cy_in_pixels)
    depth = background.depth_m.copy()
    surface = background.surface.copy()
    towel_ab = background.towel_ab.copy()
    incidence = background.incidence_cos.copy()
    owner = np.full((h, w), -1, dtype=np.int32)
    order = sorted(range(len(layered.pieces)), key=lambda i: -layered.pieces[i].rank)
    b0, b1, b2 = (np.float32(b) for b in layered.bend)
    for index in order:
        piece = layered.pieces[index]
        o = origin + normal * np.float32(piece.rank * layered.gap_m)
        polygon = piece.polygon.astype(np.float32)
        corners = o + polygon[:, :1] * ex + polygon[:, 1:] * ey
        uv = intrinsics.project(corners)
        u0, v0 = np.maximum(np.floor(uv.min(axis=0)).astype(int) - 1, 0)
        u1 = min(int(np.ceil(uv[:, 0].max())) + 1, w - 1)
        v1 = min(int(np.ceil(uv[:, 1].max())) + 1, h - 1)
        if u1 < u0 or v1 < v0:
            continue
        # Rays of the box's pixels, as a column and a row broadcast against each other.
        rx = ((np.arange(u0, u1 + 1, dtype=np.float32) - cx) / fx)[None]
        ry = ((np.arange(v0, v1 + 1, dtype=np.float32) - cy) / fy)[:, None]
        facing = rx * normal[0] + ry * normal[1] + normal[2]
        t = (o @ normal) / facing
        px = t * (rx * ex[0] + ry * ex[1] + ex[2]) - o @ ex
        py = t * (rx * ey[0] + ry * ey[1] + ey[2]) - o @ ey
        inside = (t > 0) & (owner[v0 : v1 + 1, u0 : u1 + 1] < 0)
        edges = np.roll(polygon, -1, axis=0) - polygon
        for (ax, ay), (dx, dy) in zip(polygon, edges, strict=True):
            inside &= dx * (py - ay) - dy * (px - ax) >= 0.0
        local_v, local_u = np.nonzero(inside)
        vv, uu = local_v + v0, local_u + u0
        t, px, py = t[local_v, local_u], px[local_v, local_u], py[local_v, local_u]
        bent = t + b0 * px**2 + b1 * np.sin(b2 * py)
        front = bent < depth[vv, uu]  # the gripper may stand in front
        vv, uu, px, py = vv[front], uu[front], px[front], py[front]
        local_v, local_u = local_v[front], local_u[front]
        depth[vv, uu] = bent[front]
        owner[vv, uu] = index
        surface[vv, uu] = Surface.TOWEL
        to_towel = piece.plane_to_towel.astype(np.float32)
        towel_ab[vv, uu, 0] = to_towel[0, 0] * px + to_towel[0, 1] * py + to_towel[0, 2]
        towel_ab[vv, uu, 1] = to_towel[1, 0] * px + to_towel[1, 1] * py + to_towel[1, 2]
        ray_norm = np.sqrt(rx[0, local_u] ** 2 + ry[local_v, 0] ** 2 + np.float32(1.0))
        incidence[vv, uu] = np.abs(facing[local_v, local_u]) / ray_norm
    return IdealView(depth, surface, towel_ab, incidence), owner


def _plane_point(
    layered: LayeredTowel, piece: Piece, xy: FloatArray, plane_in_camera: HomogeneousMatrix
) -> FloatArray:
    """Points of a piece (plane coordinates) in the optical frame, bent as rendered."""
    ex, ey, normal, origin = (plane_in_camera[:3, i] for i in range(4))
    flat = origin + normal * piece.rank * layered.gap_m + xy[:, :1] * ex + xy[:, 1:] * ey
    b0, b1, b2 = layered.bend
    bend = b0 * xy[:, 0] ** 2 + b1 * np.sin(b2 * xy[:, 1])
    result: FloatArray = flat * ((flat[:, 2] + bend) / flat[:, 2])[:, None]
    return result


def _visible_edges(
    layered: LayeredTowel,
    owner: np.ndarray,
    occluder: np.ndarray,
    plane_in_camera: HomogeneousMatrix,
    intrinsics: CameraIntrinsics,
) -> list[EdgeTruth]:
    """Every stretch of piece boundary that no nearer piece and no gripper hides."""
    h, w = owner.shape
    ranks = np.array([p.rank for p in layered.pieces] + [-(10**6)])
    owner_rank = ranks[owner]  # -1 indexes the sentinel: background
    seen: list[tuple[FloatArray, FloatArray]] = []
    edges: list[EdgeTruth] = []
    for index in sorted(range(len(layered.pieces)), key=lambda i: -layered.pieces[i].rank):
        piece = layered.pieces[index]
        poly = piece.polygon
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            if any(_same_segment(a, b, c, d) for c, d in seen):
                continue  # a fold line shared with a piece in front: it owns the edge
            seen.append((a, b))
            ends = intrinsics.project(
                _plane_point(layered, piece, np.stack([a, b]), plane_in_camera)
            )
            count = max(2, int(np.linalg.norm(ends[1] - ends[0]) / EDGE_SAMPLE_PX) + 1)
            s = np.linspace(0.0, 1.0, count)
            xy = a + s[:, None] * (b - a)
            pixels = intrinsics.project(_plane_point(layered, piece, xy, plane_in_camera))
            col = np.clip(np.round(pixels[:, 0]).astype(int), 0, w - 1)
            row = np.clip(np.round(pixels[:, 1]).astype(int), 0, h - 1)
            inside = (
                (pixels[:, 0] >= 0)
                & (pixels[:, 0] <= w - 1)
                & (pixels[:, 1] >= 0)
                & (pixels[:, 1] <= h - 1)
            )
            # Hidden when a nearer piece covers the pixel on both sides of the edge.
            normal = np.array([b[1] - a[1], a[0] - b[0]])
            normal /= np.linalg.norm(normal)
            visible = inside & ~occluder[row, col]
            for side in (1.0, -1.0):
                probe = intrinsics.project(
                    _plane_point(layered, piece, xy + side * 0.004 * normal, plane_in_camera)
                )
                pc = np.clip(np.round(probe[:, 0]).astype(int), 0, w - 1)
                pr = np.clip(np.round(probe[:, 1]).astype(int), 0, h - 1)
                visible &= ~(
                    (owner_rank[pr, pc] > piece.rank) & (owner_rank[row, col] > piece.rank)
                )
            for start, stop in _runs(visible):
                if stop - start < 3:
                    continue
                points = _plane_point(layered, piece, xy[[start, stop - 1]], plane_in_camera)
                edges.append(
                    EdgeTruth(
                        kind="fold" if piece.fold_edge[i] else "outline",
                        pixels=pixels[[start, stop - 1]],
                        points_in_camera=points,
                        towel_ab=piece.towel_ab(xy[[start, stop - 1]]),
                        layer=index,
                    )
                )
    return edges


def layered_frame(cell: CellConfig, seed: int) -> SimulatedFrame:
    """One seeded layered towel, rendered with the cell's camera and sensor model."""
    rng = np.random.default_rng(seed)
    return render_layered(cell, random_layered_towel(cell, rng), rng)


def render_layered(
    cell: CellConfig, layered: LayeredTowel, rng: np.random.Generator
) -> SimulatedFrame:
    """A given layered towel through the cell's camera, sensor noise drawn from ``rng``."""
    camera = cell.camera
    camera_in_base = camera.pose_in_base.matrix
    plane_in_camera = invert_pose(camera_in_base) @ layered.plane_in_base
    intrinsics = camera.camera_info.intrinsics
    view, owner = _trace(layered, plane_in_camera, intrinsics, static_view(cell))
    gripper = view.surface == Surface.GRIPPER
    edges = _visible_edges(layered, owner, gripper, plane_in_camera, intrinsics)
    frame = capture(view, camera, rng, 0.0)
    w, h = layered.towel.width_m, layered.towel.height_m
    corner_points = []
    for ab in np.array([[0.0, 0.0], [w, 0.0], [0.0, h], [w, h]]):
        holder = _piece_holding(layered, ab)
        xy = _towel_to_plane(holder, ab)[None]
        corner_points.append(_plane_point(layered, holder, xy, plane_in_camera)[0])
    corners_in_base = transform_points(camera_in_base, np.array(corner_points))
    truth = FrameTruth(
        towel_size_m=(w, h),
        held_corner=Corner.U0_V0.name,
        gripper_pixel=project_point(
            cell.hold.tcp_in_base.matrix[:3, 3], camera_in_base, intrinsics
        ),
        corners=corner_truths(corners_in_base, (w, h), view.towel_ab, camera_in_base, intrinsics),
        towel_ab=view.towel_ab.astype(np.float32),
        layers=tuple(
            LayerTruth(polygon_ab=p.towel_ab(p.polygon), rank=p.rank) for p in layered.pieces
        ),
        edges=tuple(edges),
        junctions=edge_junctions(edges),
        source="layered",
    )
    return SimulatedFrame(frame=frame, truth=truth)


_STATIC_VIEWS: dict[str, IdealView] = {}


def static_view(cell: CellConfig) -> IdealView:
    """The room with the closed holding gripper at the hold pose: nothing in it moves
    for a layered towel, so it is rendered once per cell.
    """
    key = cell.model_dump_json(include={"camera", "table", "hold", "arms"})
    if key not in _STATIC_VIEWS:
        gripper = gripper_mesh(cell.arms[cell.hold.arm].gripper, cell.hold.tcp_in_base.matrix, 0.0)
        camera = cell.camera
        gripper_view = render_ideal(
            gripper, camera.pose_in_base.matrix, camera.camera_info.intrinsics
        )
        _STATIC_VIEWS[key] = composite(room_view(cell), gripper_view)
    return _STATIC_VIEWS[key]


def _piece_holding(layered: LayeredTowel, ab: FloatArray) -> Piece:
    """The piece whose towel region contains ``ab`` (nearest if on a boundary)."""
    best, best_distance = layered.pieces[0], np.inf
    for piece in layered.pieces:
        polygon_ab = piece.towel_ab(piece.polygon)
        distance = _distance_to_polygon(ab, polygon_ab)
        if distance < best_distance:
            best, best_distance = piece, distance
    return best


def _towel_to_plane(piece: Piece, ab: FloatArray) -> FloatArray:
    a = piece.plane_to_towel[:, :2]
    return np.asarray(np.linalg.solve(a, ab - piece.plane_to_towel[:, 2]), dtype=np.float64)


def _distance_to_polygon(point: FloatArray, polygon: FloatArray) -> float:
    inside = True
    sign = np.sign(_signed_area(polygon)) or 1.0
    for i in range(len(polygon)):
        a, b = polygon[i], polygon[(i + 1) % len(polygon)]
        if sign * ((b[0] - a[0]) * (point[1] - a[1]) - (b[1] - a[1]) * (point[0] - a[0])) < -1e-9:
            inside = False
    if inside:
        return 0.0
    return min(
        point_segment_distance(point, polygon[i], polygon[(i + 1) % len(polygon)])
        for i in range(len(polygon))
    )


def _same_segment(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> bool:
    """Whether two segments coincide (either direction), to a micrometre."""
    tol = 1e-6

    def close(p: FloatArray, q: FloatArray) -> bool:
        return bool(abs(p[0] - q[0]) <= tol and abs(p[1] - q[1]) <= tol)

    return (close(a, c) and close(b, d)) or (close(a, d) and close(b, c))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    padded = np.concatenate([[False], mask, [False]])
    change = np.flatnonzero(padded[1:] != padded[:-1])
    return list(zip(change[::2].tolist(), change[1::2].tolist(), strict=True))
