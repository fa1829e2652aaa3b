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

import numpy as np
import numpy.typing as npt
from unfold_towel.configs.cell import DepthSensorConfig
from unfold_towel.frame import DepthImage
from unfold_towel.geometry import CameraIntrinsics

BoolImage = npt.NDArray[np.bool_]


def projector_shadow(
    depth_m: npt.NDArray[np.float64], intrinsics: CameraIntrinsics, baseline_m: float
) -> BoolImage:
    """Pixels the projector (``baseline_m`` along the optical x axis) cannot light.

    A surface point at column u and disparity d lands on projector column
    u - d. It is lit unless a point farther along the row, towards the
    projector, lands on the same or an earlier projector column: that point has
    larger disparity, so it is nearer and stands in the projector's ray.
    """
    seen = np.isfinite(depth_m) & (depth_m > 0)
    focal_baseline = np.float32(intrinsics.fx_in_pixels * baseline_m)
    disparity = np.where(seen, focal_baseline / np.where(seen, depth_m, 1.0).astype(np.float32), 0)
    columns = np.arange(depth_m.shape[1], dtype=np.float32)
    projector_column = np.where(seen, columns[None, :] - disparity, np.float32(np.inf))
    from_projector_side = np.minimum.accumulate(projector_column[:, ::-1], axis=1)[:, ::-1]
    nearest_beyond = np.full_like(projector_column, np.inf)
    nearest_beyond[:, :-1] = from_projector_side[:, 1:]
    # Half a pixel of slack: neighbours on one smooth surface never shadow each other.
    return seen & (nearest_beyond < projector_column - 0.5)


def depth_discontinuities(depth_m: npt.NDArray[np.float64], jump_m: float) -> BoolImage:
    """Seen pixels with a 4-neighbour more than ``jump_m`` nearer or farther, or unseen."""
    seen = np.isfinite(depth_m) & (depth_m > 0)
    z = np.where(seen, depth_m, 1e6).astype(np.float32)
    edge = np.zeros(z.shape, dtype=bool)
    rows = np.abs(z[1:] - z[:-1]) > jump_m
    cols = np.abs(z[:, 1:] - z[:, :-1]) > jump_m
    edge[1:] |= rows
    edge[:-1] |= rows
    edge[:, 1:] |= cols
    edge[:, :-1] |= cols
    return edge & seen


def apply_sensor_model(
    depth_m: npt.NDArray[np.float64],
    incidence_cos: npt.NDArray[np.float64],
    intrinsics: CameraIntrinsics,
    sensor: DepthSensorConfig,
    rng: np.random.Generator,
) -> DepthImage:
    """Noisy sensor depth (float32 metres, 0 = invalid) from exact depth (inf = nothing).

    ``incidence_cos`` is |cos| of the angle between each pixel's ray and the
    surface normal there.
    """
    focal_baseline = intrinsics.fx_in_pixels * sensor.baseline_m
    seen = np.isfinite(depth_m) & (depth_m > 0)
    rows, cols = np.nonzero(seen)
    z = depth_m[rows, cols]

    # Discontinuity pixels are dropped or, some of them, returned as a mixture
    # of the pixel and its most different 4-neighbour (a flying pixel).
    edges = depth_discontinuities(depth_m, sensor.edge_jump_m)[rows, cols]
    roll = rng.random(len(z))
    dropped = edges & (roll < sensor.edge_dropout_probability)
    flying = (
        edges & ~dropped & (roll < sensor.edge_dropout_probability + sensor.edge_flying_probability)
    )
    if flying.any():
        z = z.copy()
        z[flying] = _mixed_depth(depth_m, rows[flying], cols[flying], rng)

    disparity = focal_baseline / z + rng.normal(0.0, sensor.disparity_noise_px, size=len(z))
    step = 1.0 / sensor.subpixel_steps
    disparity = np.round(disparity / step) * step
    valid = disparity > 0
    measured = focal_baseline / np.where(valid, disparity, 1.0)
    valid &= (measured >= sensor.min_range_m) & (measured <= sensor.max_range_m)
    valid &= incidence_cos[rows, cols] >= np.cos(np.radians(sensor.max_incidence_deg))
    valid &= ~projector_shadow(depth_m, intrinsics, sensor.baseline_m)[rows, cols]
    valid &= ~dropped
    out = np.zeros(depth_m.shape, dtype=np.float32)
    out[rows[valid], cols[valid]] = measured[valid]
    return out


def _mixed_depth(
    depth_m: npt.NDArray[np.float64],
    rows: npt.NDArray[np.int64],
    cols: npt.NDArray[np.int64],
    rng: np.random.Generator,
) -> npt.NDArray[np.float64]:
    h, w = depth_m.shape
    here = depth_m[rows, cols]
    best = here.copy()
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        other = depth_m[np.clip(rows + dr, 0, h - 1), np.clip(cols + dc, 0, w - 1)]
        other = np.where(np.isfinite(other) & (other > 0), other, here)
        best = np.where(np.abs(other - here) > np.abs(best - here), other, best)
    mix = rng.random(len(here))
    result: npt.NDArray[np.float64] = mix * here + (1.0 - mix) * best
    return result
