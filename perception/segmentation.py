"""The towel's visible surface: what hangs below the gripper, in one piece with it.

The gripper's pixel comes from the cell's forward kinematics, so the search
starts from where the towel must be rather than from the largest blob, which
on a real cell is often the table or a wall.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt
from unfold_towel.errors import PerceptionError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import CameraIntrinsics, FloatArray
from unfold_towel.perception.params import PerceptionParams

BoolImage = npt.NDArray[np.bool_]

SEED_WINDOW_PX = 12
"""Half-width of the window below the grasp pixel where the towel must show."""
SEED_SEARCH_M = 0.12
"""Failing that, how far from the grasp pixel the nearest cloth may lie: a gripper held
tilted, or cloth bunched round its fingers, hangs the towel beside the fingertips."""
MEDIAN_KERNEL_PX = 5
COARSE_STEP = 4
ROI_MARGIN_PX = 8
OCCLUDER_MARGIN_M = 0.02
SHADOW_GAP_PX = 4
"""Strips of missing depth this wide inside the towel are bridged."""
SHADOW_JOIN_M = 0.2
SHADOW_JOINS = 3
SHADOW_MIN_PIECE_PX = 50
"""Nearer than the towel around it by this much: something in front, hiding its border."""
"""Smooths the ragged silhouette that edge dropout and flying pixels leave."""


@dataclass(frozen=True)
class Segmentation:
    mask: BoolImage
    """(h, w) the towel's visible surface."""
    hidden_by: BoolImage
    """(h, w) pixels of things in front of the towel or holding it (gripper, arm)."""
    grasp_point_camera_m: FloatArray
    """(3,) where gripper A holds the towel, in the optical frame."""
    down_in_image: FloatArray
    """(2,) unit image direction of gravity at the grasp pixel."""
    grasp_pixel: tuple[float, float]
    box: tuple[slice, slice]
    """Rows and columns that hold the towel and the gripper, with a margin."""


def validate_frame(frame: DepthFrame, grasp_pixel: tuple[float, float]) -> None:
    """Reject what no perception can work from, naming the problem.

    The frame's shape already matches its intrinsics: DepthFrame checks that.
    """
    depth = frame.depth_m
    k = frame.intrinsics
    if depth.dtype != np.float32:
        raise PerceptionError(f"depth image must be float32 metres, got dtype {depth.dtype}")
    low, high = float(np.min(depth)), float(np.max(depth))  # NaN anywhere makes both NaN
    if not (np.isfinite(low) and np.isfinite(high)):
        raise PerceptionError("depth image holds NaN or infinite values; use 0 for no reading")
    if low < 0:
        raise PerceptionError("depth image holds negative values; use 0 for no reading")
    if high <= 0:
        raise PerceptionError("depth image is empty: no pixel has a reading")
    u, v = grasp_pixel
    if not (np.isfinite(u) and np.isfinite(v)):
        raise PerceptionError("grasp pixel is not a number")
    if not (0 <= u <= k.width_in_pixels - 1 and 0 <= v <= k.height_in_pixels - 1):
        raise PerceptionError(
            f"grasp pixel ({u:.1f}, {v:.1f}) is outside the {k.width_in_pixels}x"
            f"{k.height_in_pixels} image"
        )


def segment_towel(
    frame: DepthFrame,
    grasp_pixel: tuple[float, float],
    grasp_point_camera_m: FloatArray | None,
    params: PerceptionParams,
) -> Segmentation:
    depth = frame.depth_m
    k = frame.intrinsics
    h, w = depth.shape
    gu, gv = grasp_pixel
    down_camera = frame.camera_in_base[:3, :3].T @ np.array([0.0, 0.0, -1.0])
    if grasp_point_camera_m is None:
        grasp_point_camera_m = _grasp_point_from_depth(frame, grasp_pixel)
    grasp = np.asarray(grasp_point_camera_m, dtype=np.float64)
    reach = k.fy_in_pixels / max(grasp[2], 0.1)
    # A coarse pass on every fourth pixel finds the towel's box; the fine pass works in it.
    coarse_labels, _, coarse_sizes = _components(
        depth, grasp, down_camera, params, k, COARSE_STEP, None
    )
    coarse_seed = _seed_window(
        coarse_labels,
        gu / COARSE_STEP,
        gv / COARSE_STEP,
        down_camera,
        reach / COARSE_STEP,
        SEED_WINDOW_PX // COARSE_STEP,
    )
    coarse_seed = coarse_seed[coarse_seed > 0]
    box = (slice(0, h), slice(0, w))
    if coarse_seed.size:
        # The box must hold every piece the fine pass may join across shadows: sampled
        # every fourth pixel, a fold's shadow or depth step cuts the towel more often.
        coarse_towel = _across_shadows(
            coarse_labels,
            coarse_sizes,
            int(np.bincount(coarse_seed).argmax()),
            depth[::COARSE_STEP, ::COARSE_STEP],
            gap_px=SHADOW_GAP_PX // COARSE_STEP + 1,
            min_piece_px=max(SHADOW_MIN_PIECE_PX // COARSE_STEP**2, 2),
        )
        # A towel seen edge-on, a few pixels wide, falls apart at every fourth pixel
        # into crumbs: then the fine pass searches the whole frame instead.
        if coarse_towel.sum() * COARSE_STEP**2 >= params.min_towel_pixels:
            rows, cols = np.nonzero(coarse_towel)
            margin = COARSE_STEP + ROI_MARGIN_PX
            v0 = max(int(rows.min()) * COARSE_STEP - margin, 0)
            v1 = min(int(rows.max()) * COARSE_STEP + margin + 1, h)
            u0 = max(int(cols.min()) * COARSE_STEP - margin, 0)
            u1 = min(int(cols.max()) * COARSE_STEP + margin + 1, w)
            v0 = min(v0, max(int(gv) - margin, 0))  # keep the gripper in the box
            box = (slice(v0, v1), slice(u0, u1))
    labels, holder_box, sizes = _components(depth, grasp, down_camera, params, k, 1, box)
    seed = _seed_window(
        labels, gu - box[1].start, gv - box[0].start, down_camera, reach, SEED_WINDOW_PX
    )
    seed = seed[seed > 0]
    if seed.size == 0:
        raise PerceptionError(
            f"no towel in view: nothing hangs below the grasp pixel ({gu:.0f}, {gv:.0f})"
        )
    towel = _across_shadows(
        labels,
        sizes,
        int(np.bincount(seed).argmax()),
        depth[box],
        SHADOW_GAP_PX,
        SHADOW_MIN_PIECE_PX,
    )
    # Holes inside the towel are sensor dropouts (the projector's shadow of a nearer
    # layer), not background: the towel's surface goes on behind them.
    filled = _fill_holes(towel)
    in_box = cv2.medianBlur(filled.astype(np.uint8), MEDIAN_KERNEL_PX) > 0
    count = int(in_box.sum())
    if count < params.min_towel_pixels:
        raise PerceptionError(
            f"no towel in view: only {count} pixels hang below the grasp pixel "
            f"(at least {params.min_towel_pixels} expected)"
        )
    # Whatever stands in front of the towel hides its border there: no edge is claimed.
    d_box = depth[box]
    towel_depth = np.where(in_box, d_box, np.float32(np.inf)).astype(np.float32)
    local_near = cv2.erode(towel_depth, np.ones((7, 7), np.uint8))
    nearer = (
        (d_box > 0)
        & ~in_box
        & np.isfinite(local_near)
        & (d_box < local_near - np.float32(OCCLUDER_MARGIN_M))
    )
    mask = np.zeros((h, w), dtype=bool)
    mask[box] = in_box
    hidden_by = np.zeros((h, w), dtype=bool)
    hidden_by[box] = holder_box | nearer
    down_image = k.project(grasp + 0.1 * down_camera)[0] - k.project(grasp)[0]
    return Segmentation(
        mask=mask,
        hidden_by=hidden_by,
        grasp_point_camera_m=grasp,
        down_in_image=down_image / np.linalg.norm(down_image),
        grasp_pixel=(float(gu), float(gv)),
        box=box,
    )


def _components(
    depth_full: npt.NDArray[np.float32],
    grasp: FloatArray,
    down_camera: FloatArray,
    params: PerceptionParams,
    k: CameraIntrinsics,
    step: int,
    box: tuple[slice, slice] | None,
) -> tuple[npt.NDArray[np.int32], BoolImage, npt.NDArray[np.int32]]:
    """Labels of pieces of surface near the grasp point and below it, the holder's pixels,
    and each label's size.

    On every ``step``-th pixel, or inside ``box`` at full resolution.
    """
    if box is None:
        depth = depth_full[::step, ::step]
        us = np.arange(0, depth_full.shape[1], step, dtype=np.float32)
        vs = np.arange(0, depth_full.shape[0], step, dtype=np.float32)
    else:
        depth = depth_full[box]
        us = np.arange(box[1].start, box[1].stop, dtype=np.float32)
        vs = np.arange(box[0].start, box[0].stop, dtype=np.float32)
    xs = ((us - np.float32(k.cx_in_pixels)) / np.float32(k.fx_in_pixels))[None]
    ys = ((vs - np.float32(k.cy_in_pixels)) / np.float32(k.fy_in_pixels))[:, None]
    # A pixel's point is depth * ray; its height below the grasp point is linear in depth.
    down = down_camera.astype(np.float32)
    ray_down = xs * down[0] + ys * down[1] + down[2]
    below = ray_down * depth - np.float32(grasp @ down_camera)
    ray_sq = xs * xs + ys * ys + np.float32(1.0)
    ray_grasp = xs * np.float32(grasp[0]) + ys * np.float32(grasp[1]) + np.float32(grasp[2])
    distance_sq = (ray_sq * depth - 2 * ray_grasp) * depth + np.float32(grasp @ grasp)
    near_grasp = (depth > 0) & (distance_sq <= np.float32(params.max_reach_m**2))
    holder = near_grasp & (below < np.float32(params.gripper_clearance_m))
    candidate = near_grasp & ~holder & ~_far_side_of_jumps(depth, params.surface_jump_m)
    _, labels, stats, _ = cv2.connectedComponentsWithStats(
        candidate.astype(np.uint8), connectivity=4
    )
    return labels, holder, stats[:, cv2.CC_STAT_AREA]


def _across_shadows(
    labels: npt.NDArray[np.int32],
    sizes: npt.NDArray[np.int32],
    seed: int,
    depth: npt.NDArray[np.float32],
    gap_px: int,
    min_piece_px: int,
) -> BoolImage:
    """The seed's piece of surface, with the pieces a thin strip of missing depth cuts off.

    A fold's nearer layer shadows the projector's light on the layer behind, and
    the strip of no reading can cut the towel in two. A piece joins when it
    touches the towel across such a strip at about the towel's depth there.
    """
    towel = labels == seed
    valid = depth > 0
    kernel = np.ones((2 * gap_px + 1,) * 2, np.uint8)
    for _ in range(SHADOW_JOINS):
        reach = cv2.dilate(towel.astype(np.uint8), kernel) > 0
        near = np.bincount(labels[reach & ~towel], minlength=len(sizes))
        near[0] = 0
        touching = np.flatnonzero((near > 0) & (sizes >= min_piece_px))  # no flying pixels
        joined = False
        for label in touching:
            piece = labels == label
            contact = reach & piece
            towel_near = towel & (cv2.dilate(contact.astype(np.uint8), kernel) > 0) & valid
            if not towel_near.any():
                continue
            jump = abs(float(np.median(depth[contact])) - float(np.median(depth[towel_near])))
            if jump <= SHADOW_JOIN_M:
                towel |= piece
                joined = True
        if not joined:
            break
    result: BoolImage = towel
    return result


def _fill_holes(mask: BoolImage) -> BoolImage:
    """The mask with every region it encloses filled in."""
    outside = np.zeros((mask.shape[0] + 2, mask.shape[1] + 2), np.uint8)
    outside[1:-1, 1:-1] = mask
    cv2.floodFill(outside, None, (0, 0), 2)
    result: BoolImage = outside[1:-1, 1:-1] != 2
    return result


def _far_side_of_jumps(depth: npt.NDArray[np.float32], jump_m: float) -> BoolImage:
    """The farther pixel of every neighbouring pair whose depths differ by more than a jump."""
    far = np.zeros(depth.shape, dtype=bool)
    jump = np.float32(jump_m)
    step = depth[1:] - depth[:-1]
    far[1:] |= step > jump
    far[:-1] |= step < -jump
    step = depth[:, 1:] - depth[:, :-1]
    far[:, 1:] |= step > jump
    far[:, :-1] |= step < -jump
    return far


def _seed_window(
    labels: npt.NDArray[np.int32],
    gu: float,
    gv: float,
    down: FloatArray,
    px_per_m: float,
    half: int,
) -> npt.NDArray[np.int32]:
    """Labels just below the grasp pixel, past the fingertips; else the label of the
    surface nearest the grasp pixel within SEED_SEARCH_M of it (none when there is none)."""
    step = np.array([down[0], down[1]]) / max(np.hypot(down[0], down[1]), 1e-9)
    centre = np.array([gu, gv]) + step * (0.04 * px_per_m + half)
    u, v = round(centre[0]), round(centre[1])
    h, w = labels.shape
    window = labels[
        max(v - half, 0) : min(v + half + 1, h), max(u - half, 0) : min(u + half + 1, w)
    ]
    result: npt.NDArray[np.int32] = window.ravel()
    if (result > 0).any():
        return result
    reach = max(round(SEED_SEARCH_M * px_per_m), 1)
    u0, v0 = max(round(gu) - reach, 0), max(round(gv) - reach, 0)
    around = labels[v0 : min(round(gv) + reach + 1, h), u0 : min(round(gu) + reach + 1, w)]
    rows, cols = np.nonzero(around)
    if rows.size == 0:
        return result
    distance_sq = (cols + u0 - gu) ** 2 + (rows + v0 - gv) ** 2
    nearest = int(np.argmin(distance_sq))
    if distance_sq[nearest] > reach**2:
        return result
    return np.array([around[rows[nearest], cols[nearest]]], dtype=np.int32)


def _grasp_point_from_depth(frame: DepthFrame, grasp_pixel: tuple[float, float]) -> FloatArray:
    """Without forward kinematics: the towel's depth just below the grasp pixel."""
    depth = frame.depth_m
    h, w = depth.shape
    u, v = round(grasp_pixel[0]), round(grasp_pixel[1])
    window = depth[max(v, 0) : min(v + 30, h), max(u - 8, 0) : min(u + 9, w)]
    seen = window[window > 0]
    if seen.size == 0:
        raise PerceptionError(
            f"no towel in view: no depth reading just below the grasp pixel ({u}, {v})"
        )
    z = float(np.median(seen))
    point: FloatArray = frame.intrinsics.deproject(np.array([[u, v]], dtype=float), z)[0]
    return point
