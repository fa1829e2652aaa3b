"""Shared geometric vocabulary: poses, camera intrinsics, and their shapes.

Every room speaks these types so that a matrix's frame is never guessed:
a pose named ``a_in_b`` maps coordinates expressed in frame ``a`` into frame
``b`` (``p_b = a_in_b @ p_a``). Units are SI (metres, radians); frames follow
REP-103 (x forward, y left, z up for bodies; x right, y down, z forward for
optical frames).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

FloatArray: TypeAlias = npt.NDArray[np.float64]

HomogeneousMatrix: TypeAlias = FloatArray
"""(4, 4) rigid transform ``a_in_b``; rotation orthonormal, last row (0, 0, 0, 1)."""

JointConfiguration: TypeAlias = FloatArray
"""(n,) joint positions in radians (revolute) or metres (prismatic)."""

IntArray: TypeAlias = npt.NDArray[np.int64]

Vector3: TypeAlias = FloatArray
"""(3,) vector in metres, or a unit direction."""


def rotation_from_rpy(rpy: npt.ArrayLike) -> FloatArray:
    """URDF convention: fixed-axis roll about x, then pitch about y, then yaw about z."""
    roll, pitch, yaw = np.asarray(rpy, dtype=np.float64)
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def pose_from_xyz_rpy(xyz: npt.ArrayLike, rpy: npt.ArrayLike) -> HomogeneousMatrix:
    pose = np.eye(4)
    pose[:3, :3] = rotation_from_rpy(rpy)
    pose[:3, 3] = np.asarray(xyz, dtype=np.float64)
    return pose


def invert_pose(a_in_b: HomogeneousMatrix) -> HomogeneousMatrix:
    """``b_in_a`` from ``a_in_b``, without a general matrix inverse."""
    b_in_a = np.eye(4)
    rotation = a_in_b[:3, :3]
    b_in_a[:3, :3] = rotation.T
    b_in_a[:3, 3] = -rotation.T @ a_in_b[:3, 3]
    return b_in_a


def transform_points(a_in_b: HomogeneousMatrix, points_in_a: npt.ArrayLike) -> FloatArray:
    """(n, 3) points in frame ``a`` to frame ``b``."""
    points = np.asarray(points_in_a, dtype=np.float64).reshape(-1, 3)
    result: FloatArray = points @ a_in_b[:3, :3].T + a_in_b[:3, 3]
    return result


def angle_between(u: npt.ArrayLike, v: npt.ArrayLike) -> float:
    """Angle in radians between two nonzero 3-vectors, stable near 0 and pi.

    Written out in scalars: it sits in IK's inner loop, where ``np.cross``
    costs more than the rest of an iteration.
    """
    ax, ay, az = (float(c) for c in np.asarray(u, dtype=np.float64).reshape(3))
    bx, by, bz = (float(c) for c in np.asarray(v, dtype=np.float64).reshape(3))
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole model of a rectified depth image (ROS camera_info ``K``; distortion ignored
    because depth sensors of this class deliver registered, undistorted depth).
    """

    width_in_pixels: int
    height_in_pixels: int
    fx_in_pixels: float
    fy_in_pixels: float
    cx_in_pixels: float
    cy_in_pixels: float

    @property
    def matrix(self) -> FloatArray:
        return np.array(
            [
                [self.fx_in_pixels, 0.0, self.cx_in_pixels],
                [0.0, self.fy_in_pixels, self.cy_in_pixels],
                [0.0, 0.0, 1.0],
            ]
        )

    def project(self, points_in_camera: npt.ArrayLike) -> FloatArray:
        """(n, 3) points in the optical frame to (n, 2) pixel coordinates (u right, v down)."""
        points = np.asarray(points_in_camera, dtype=np.float64).reshape(-1, 3)
        z = points[:, 2]
        if np.any(z <= 0.0):
            raise ValueError("cannot project a point at or behind the camera plane (z <= 0)")
        u = self.fx_in_pixels * points[:, 0] / z + self.cx_in_pixels
        v = self.fy_in_pixels * points[:, 1] / z + self.cy_in_pixels
        return np.stack([u, v], axis=1)

    def deproject(self, pixels: npt.ArrayLike, depth_in_meters: npt.ArrayLike) -> FloatArray:
        """(n, 2) pixels with (n,) depths along the optical axis to (n, 3) points."""
        uv = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        z = np.asarray(depth_in_meters, dtype=np.float64).reshape(-1)
        x = (uv[:, 0] - self.cx_in_pixels) / self.fx_in_pixels * z
        y = (uv[:, 1] - self.cy_in_pixels) / self.fy_in_pixels * z
        return np.stack([x, y, z], axis=1)


def view_axes(point: npt.ArrayLike, camera_xyz: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Horizontal unit vectors at ``point`` (z-up base frame): towards the camera, and
    across its view (that turned a quarter left about +z)."""
    towards = np.asarray(camera_xyz, dtype=np.float64) - np.asarray(point, dtype=np.float64)
    towards[2] = 0.0
    towards /= max(float(np.linalg.norm(towards)), 1e-9)
    return towards, np.array([-towards[1], towards[0], 0.0])


def point_segment_distance(p: FloatArray, a: FloatArray, b: FloatArray) -> float:
    """Distance from 2-D point p to segment ab, in plain floats: feature code calls it
    thousands of times per frame on 2-vectors, where numpy's overhead dominates."""
    px, py, ax, ay = float(p[0]), float(p[1]), float(a[0]), float(a[1])
    abx, aby = float(b[0]) - ax, float(b[1]) - ay
    t = ((px - ax) * abx + (py - ay) * aby) / max(abx * abx + aby * aby, 1e-12)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(px - ax - t * abx, py - ay - t * aby)


def point_polyline_distance(p: FloatArray, polyline: FloatArray) -> float:
    """Distance from 2-D point p to a (k, 2) polyline."""
    return min(
        point_segment_distance(p, polyline[i], polyline[i + 1]) for i in range(len(polyline) - 1)
    )


def polygon_area(polygon: FloatArray) -> float:
    """Signed area of a (k, 2) polygon: positive when counter-clockwise (x right, y up).

    In plain floats: topology calls it on thousands of triangles and quadrilaterals
    per frame, where numpy's per-call cost dwarfs the arithmetic.
    """
    points = polygon.tolist()
    total = 0.0
    x0, y0 = points[-1]
    for x1, y1 in points:
        total += x0 * y1 - x1 * y0
        x0, y0 = x1, y1
    return 0.5 * total


def convex_intersection(subject: FloatArray, clip: FloatArray) -> FloatArray:
    """The overlap of two convex (k, 2) polygons (Sutherland-Hodgman), possibly empty.

    Topology compares a few dozen triangles and quadrilaterals per configuration; a
    general polygon library would cost more in conversions than this costs in all.
    """
    sign = 1.0 if polygon_area(clip) >= 0.0 else -1.0
    result = [tuple(p) for p in subject.tolist()]
    k = len(clip)
    for i in range(k):
        if not result:
            break
        ax, ay = float(clip[i, 0]), float(clip[i, 1])
        bx, by = float(clip[(i + 1) % k, 0]), float(clip[(i + 1) % k, 1])
        ex, ey = bx - ax, by - ay
        points, result = result, []
        sides = [sign * (ex * (py - ay) - ey * (px - ax)) for px, py in points]
        for j, (p, s) in enumerate(zip(points, sides, strict=True)):
            q, t = points[j - 1], sides[j - 1]
            if s >= 0.0:
                if t < 0.0:
                    result.append(_crossing(q, p, t, s))
                result.append(p)
            elif t >= 0.0:
                result.append(_crossing(q, p, t, s))
    return np.array(result, dtype=np.float64).reshape(-1, 2)


def _crossing(
    q: tuple[float, float], p: tuple[float, float], t: float, s: float
) -> tuple[float, float]:
    f = t / (t - s)
    return (q[0] + f * (p[0] - q[0]), q[1] + f * (p[1] - q[1]))


def project_onto_polyline(
    polyline: FloatArray, points: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """For (n, 2) points, the arc length along a (k, 2) polyline of the nearest point on it,
    and the distance to that point: where a pixel lies along an edge."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    best = np.full(len(points), np.inf)
    along = np.zeros(len(points))
    travelled = 0.0
    for a, b in itertools.pairwise(np.asarray(polyline, dtype=np.float64)):
        ab = b - a
        length = float(np.hypot(ab[0], ab[1]))
        t = np.clip((points - a) @ ab / max(length * length, 1e-12), 0.0, 1.0)
        distance = np.linalg.norm(a + t[:, None] * ab - points, axis=1)
        closer = distance < best
        best[closer] = distance[closer]
        along[closer] = travelled + t[closer] * length
        travelled += length
    return along, best


def values_along_polyline(
    polyline: FloatArray, values: FloatArray, arc_length: FloatArray
) -> FloatArray:
    """(n, d) values given at a polyline's vertices, interpolated at arc lengths along it."""
    vertices = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(polyline, axis=0), axis=1))])
    result: FloatArray = np.stack(
        [np.interp(arc_length, vertices, values[:, j]) for j in range(values.shape[1])], axis=1
    )
    return result
