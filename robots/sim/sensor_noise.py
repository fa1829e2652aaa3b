"""What a structured-light depth sensor does to a perfect depth image.

The sensor measures disparity of a projected speckle pattern, so its errors
live in disparity: Gaussian noise and quantisation in 1/8 pixel steps, which
become axial noise growing with z^2. It returns nothing where the projector
cannot light the surface (the shadow beside every foreground edge), where the
surface is too oblique for the speckle to be matched, or out of range; along
depth discontinuities the correlation window straddles both sides, so pixels
there are often lost or come back at a depth between the two.
"""

from __future__ import annotations

import functools

import numpy as np
import numpy.typing as npt
from unfold_towel.configs.cell import DepthSensorConfig
from unfold_towel.frame import DepthImage
from unfold_towel.geometry import CameraIntrinsics

BoolImage = npt.NDArray[np.bool_]


UNSEEN_M = np.float32(1e6)
"""Depth standing in for "nothing seen": far enough to shadow nothing and to jump from anything."""


def _filled(depth_m: npt.NDArray[np.floating]) -> tuple[npt.NDArray[np.float32], BoolImage]:
    seen = np.isfinite(depth_m) & (depth_m > 0)
    return np.where(seen, depth_m, UNSEEN_M).astype(np.float32), seen


def projector_shadow(
    depth_m: npt.NDArray[np.floating], intrinsics: CameraIntrinsics, baseline_m: float
) -> BoolImage:
    """Pixels the projector (``baseline_m`` along the optical x axis) cannot light.

    A surface point at column u and disparity d lands on projector column
    u - d. It is lit unless a point farther along the row, towards the
    projector, lands on the same or an earlier projector column: that point has
    larger disparity, so it is nearer and stands in the projector's ray.
    """
    return _shadow(*_filled(depth_m), intrinsics, baseline_m)


def _shadow(
    z: npt.NDArray[np.float32], seen: BoolImage, intrinsics: CameraIntrinsics, baseline_m: float
) -> BoolImage:
    focal_baseline = np.float32(intrinsics.fx_in_pixels * baseline_m)
    columns = np.arange(z.shape[1], dtype=np.float32)
    projector_column = columns[None, :] - focal_baseline / z
    from_projector_side = np.minimum.accumulate(projector_column[:, ::-1], axis=1)[:, ::-1]
    nearest_beyond = np.full_like(projector_column, np.inf)
    nearest_beyond[:, :-1] = from_projector_side[:, 1:]
    # Half a pixel of slack: neighbours on one smooth surface never shadow each other.
    return seen & (nearest_beyond < projector_column - 0.5)


def depth_discontinuities(depth_m: npt.NDArray[np.floating], jump_m: float) -> BoolImage:
    """Seen pixels with a 4-neighbour more than ``jump_m`` nearer or farther, or unseen."""
    return _discontinuities(*_filled(depth_m), jump_m)


def _discontinuities(z: npt.NDArray[np.float32], seen: BoolImage, jump_m: float) -> BoolImage:
    edge = np.zeros(z.shape, dtype=bool)
    rows = np.abs(z[1:] - z[:-1]) > jump_m
    cols = np.abs(z[:, 1:] - z[:, :-1]) > jump_m
    edge[1:] |= rows
    edge[:-1] |= rows
    edge[:, 1:] |= cols
    edge[:, :-1] |= cols
    return edge & seen


def apply_sensor_model(
    depth_m: npt.NDArray[np.floating],
    incidence_cos: npt.NDArray[np.floating],
    intrinsics: CameraIntrinsics,
    sensor: DepthSensorConfig,
    rng: np.random.Generator,
) -> DepthImage:
    """Noisy sensor depth (float32 whole millimetres in metres, 0 = invalid) from exact
    depth (inf = nothing).

    ``incidence_cos`` is |cos| of the angle between each pixel's ray and the
    surface normal there.
    """
    # Work on the seen pixels only, in float32: this runs for every simulated frame.
    focal_baseline = np.float32(intrinsics.fx_in_pixels * sensor.baseline_m)
    filled, seen = _filled(depth_m)
    blocked = _shadow(filled, seen, intrinsics, sensor.baseline_m)
    blocked |= incidence_cos < np.cos(np.radians(sensor.max_incidence_deg))
    flat = np.flatnonzero(seen & ~blocked)
    z = filled.ravel()[flat]

    # Discontinuity pixels are dropped or, some of them, returned as a mixture
    # of the pixel and its most different 4-neighbour (a flying pixel).
    edge = np.flatnonzero(_discontinuities(filled, seen, sensor.edge_jump_m).ravel()[flat])
    roll = rng.random(len(edge), dtype=np.float32)
    dropped = edge[roll < sensor.edge_dropout_probability]
    flying = edge[
        (roll >= sensor.edge_dropout_probability)
        & (roll < sensor.edge_dropout_probability + sensor.edge_flying_probability)
    ]
    if len(flying):
        rows, cols = np.divmod(flat[flying], depth_m.shape[1])
        z[flying] = _mixed_depth(depth_m, rows, cols, rng)

    noise = rng.standard_normal(len(z), dtype=np.float32)
    disparity = focal_baseline / z + np.float32(sensor.disparity_noise_px) * noise
    table = _depth_by_disparity_step(
        float(focal_baseline), sensor.subpixel_steps, sensor.min_range_m, sensor.max_range_m
    )
    step = np.rint(disparity * np.float32(sensor.subpixel_steps)).astype(np.int64)
    measured = table[np.clip(step, 0, len(table) - 1)]
    measured[dropped] = 0.0
    out = np.zeros(depth_m.size, dtype=np.float32)
    out[flat] = measured
    return out.reshape(depth_m.shape)


@functools.lru_cache(maxsize=8)
def _depth_by_disparity_step(
    focal_baseline: float, subpixel_steps: int, min_range_m: float, max_range_m: float
) -> npt.NDArray[np.float32]:
    """Delivered depth for each whole disparity step: out of range is 0, and the rest is
    whole millimetres, as OpenNI drivers publish it (computed in float64, so a value is
    exactly what a 16-bit millimetre PNG reads back as). The last entry is nearer than
    the minimum range and catches every larger disparity.
    """
    top = int(np.floor(focal_baseline * subpixel_steps / min_range_m)) + 1
    disparity = np.arange(top + 1, dtype=np.float64) / subpixel_steps
    with np.errstate(divide="ignore"):
        depth = focal_baseline / disparity
    in_range = (depth >= min_range_m) & (depth <= max_range_m)
    millimetres = np.where(in_range, np.round(depth * 1000.0), 0.0)
    return (millimetres / 1000.0).astype(np.float32)


def _mixed_depth(
    depth_m: npt.NDArray[np.floating],
    rows: npt.NDArray[np.int64],
    cols: npt.NDArray[np.int64],
    rng: np.random.Generator,
) -> npt.NDArray[np.floating]:
    h, w = depth_m.shape
    here = depth_m[rows, cols]
    best = here.copy()
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        other = depth_m[np.clip(rows + dr, 0, h - 1), np.clip(cols + dc, 0, w - 1)]
        other = np.where(np.isfinite(other) & (other > 0), other, here)
        best = np.where(np.abs(other - here) > np.abs(best - here), other, best)
    mix = rng.random(len(here))
    result: npt.NDArray[np.floating] = mix * here + (1.0 - mix) * best
    return result
