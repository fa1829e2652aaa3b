"""Exact z-buffer rendering of triangle meshes through a pinhole camera.

The simulated depth camera needs more than depth: which surface every pixel
sees, where on the towel that surface point lies, and the surface normal (for
the sensor's grazing-angle dropout). A rasteriser gives all of these from the
same pass, exactly for the triangulated geometry, and runs on the CPU in
numpy without a display or GPU. Depth is exact for planar triangles because
1/z is affine in image coordinates; attributes use perspective-correct
barycentrics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from unfold_towel.geometry import CameraIntrinsics, FloatArray, IntArray

NEAR_PLANE_M = 0.05
"""Triangles with a vertex closer than this are dropped, not clipped: scenes keep
their geometry away from the camera, so this only removes what is behind it."""


@dataclass(frozen=True)
class Raster:
    """Per-pixel result of one rendering; pixel (u, v) is at ``[v, u]``."""

    depth_m: npt.NDArray[np.float64]
    """(h, w) depth along the optical axis; ``inf`` where no triangle is seen."""
    face: npt.NDArray[np.int64]
    """(h, w) index of the visible triangle, -1 where none."""
    barycentric: npt.NDArray[np.float64]
    """(h, w, 3) perspective-correct weights of the visible triangle's vertices."""

    @property
    def hit(self) -> npt.NDArray[np.bool_]:
        return self.face >= 0

    def interpolate(self, faces: IntArray, values: FloatArray) -> FloatArray:
        """Per-vertex ``values`` (n, k) at every pixel, NaN where no triangle is seen."""
        out = np.full((*self.face.shape, values.shape[1]), np.nan)
        hit = self.hit
        corners = faces[self.face[hit]]
        weights = self.barycentric[hit]
        out[hit] = np.einsum("pi,pik->pk", weights, values[corners])
        return out


def rasterize(
    points_in_camera: FloatArray, faces: IntArray, intrinsics: CameraIntrinsics
) -> Raster:
    """Render triangles ``faces`` over vertices ``points_in_camera`` (optical frame)."""
    width, height = intrinsics.width_in_pixels, intrinsics.height_in_pixels
    z = points_in_camera[:, 2]
    front = z > NEAR_PLANE_M
    safe_z = np.where(front, z, 1.0)
    u = intrinsics.fx_in_pixels * points_in_camera[:, 0] / safe_z + intrinsics.cx_in_pixels
    v = intrinsics.fy_in_pixels * points_in_camera[:, 1] / safe_z + intrinsics.cy_in_pixels

    keep = front[faces].all(axis=1)
    tri = faces[keep]
    tri_index = np.flatnonzero(keep)
    u0, u1, u2 = u[tri].T
    v0, v1, v2 = v[tri].T
    iz0, iz1, iz2 = 1.0 / z[tri].T
    area = (u1 - u0) * (v2 - v0) - (u2 - u0) * (v1 - v0)
    x_lo = np.clip(np.ceil(np.minimum(np.minimum(u0, u1), u2)), 0, width).astype(np.int64)
    x_hi = np.clip(np.floor(np.maximum(np.maximum(u0, u1), u2)), -1, width - 1).astype(np.int64)
    y_lo = np.clip(np.ceil(np.minimum(np.minimum(v0, v1), v2)), 0, height).astype(np.int64)
    y_hi = np.clip(np.floor(np.maximum(np.maximum(v0, v1), v2)), -1, height - 1).astype(np.int64)
    box_w = np.maximum(x_hi - x_lo + 1, 0)
    box_h = np.maximum(y_hi - y_lo + 1, 0)
    live = (np.abs(area) > 1e-12) & (box_w > 0) & (box_h > 0)
    counts = np.where(live, box_w * box_h, 0)

    # Barycentric weights of vertices 1 and 2 and the inverse depth are affine in
    # the pixel coordinates: precompute their coefficients once per triangle.
    inv_area = np.where(live, 1.0 / np.where(live, area, 1.0), 0.0)
    a1, b1 = (v2 - v0) * inv_area, -(u2 - u0) * inv_area
    c1 = -(a1 * u0 + b1 * v0)
    a2, b2 = -(v1 - v0) * inv_area, (u1 - u0) * inv_area
    c2 = -(a2 * u0 + b2 * v0)

    which = np.repeat(np.arange(len(tri)), counts)
    start = np.cumsum(counts) - counts
    offset = np.arange(len(which)) - start[which]
    bw = box_w[which]
    px = x_lo[which] + offset % bw
    py = y_lo[which] + offset // bw
    pxf, pyf = px.astype(np.float64), py.astype(np.float64)
    l1 = a1[which] * pxf + b1[which] * pyf + c1[which]
    l2 = a2[which] * pxf + b2[which] * pyf + c2[which]
    l0 = 1.0 - l1 - l2
    inside = (l0 >= 0.0) & (l1 >= 0.0) & (l2 >= 0.0)
    which, px, py, l0, l1, l2 = (
        which[inside],
        px[inside],
        py[inside],
        l0[inside],
        l1[inside],
        l2[inside],
    )
    w0, w1, w2 = l0 * iz0[which], l1 * iz1[which], l2 * iz2[which]
    inv_depth = w0 + w1 + w2
    depth = 1.0 / inv_depth

    pixel = py * width + px
    zbuffer = np.full(width * height, np.inf)
    np.minimum.at(zbuffer, pixel, depth)
    win = depth <= zbuffer[pixel]
    face = np.full(width * height, -1, dtype=np.int64)
    face[pixel[win]] = tri_index[which[win]]
    bary = np.zeros((width * height, 3))
    bary[pixel[win]] = np.stack([w0[win], w1[win], w2[win]], axis=1) / inv_depth[win, None]
    return Raster(
        depth_m=zbuffer.reshape(height, width),
        face=face.reshape(height, width),
        barycentric=bary.reshape(height, width, 3),
    )


def face_normals(points: FloatArray, faces: IntArray) -> FloatArray:
    """(f, 3) unit normals (right-handed in vertex order); zero for degenerate triangles."""
    a, b, c = points[faces[:, 0]], points[faces[:, 1]], points[faces[:, 2]]
    normal = np.cross(b - a, c - a)
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    result: FloatArray = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
    return result
