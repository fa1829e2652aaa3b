"""Capsule envelopes of link meshes.

A capsule that contains every vertex of a link's collision mesh is a
conservative stand-in that coal tests in about a microsecond, where
mesh-against-mesh tests cost tens; this is what makes sampling whole
trajectories for collisions affordable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from unfold_towel.geometry import FloatArray


@dataclass(frozen=True)
class Capsule:
    """Segment from ``start`` to ``end`` (metres, mesh frame) swept by a sphere of ``radius``."""

    start: FloatArray
    end: FloatArray
    radius: float

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.end - self.start))

    def distance_to(self, points: npt.ArrayLike) -> FloatArray:
        """Signed distance of (n, 3) points to the capsule surface (negative inside)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        axis = self.end - self.start
        length_sq = float(axis @ axis)
        if length_sq == 0.0:
            t = np.zeros(len(p))
        else:
            t = np.clip((p - self.start) @ axis / length_sq, 0.0, 1.0)
        closest = self.start + t[:, None] * axis
        result: FloatArray = np.linalg.norm(p - closest, axis=1) - self.radius
        return result


def enclosing_capsule(vertices: npt.ArrayLike) -> Capsule:
    """The capsule along the vertices' principal axis that just contains all of them.

    The radius is the largest distance from the axis; the segment is then as
    short as that radius allows, each end set by the vertex that needs it most.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if len(v) == 0:
        raise ValueError("cannot enclose an empty mesh")
    centre = v.mean(axis=0)
    offsets = v - centre
    axis = np.linalg.svd(offsets, full_matrices=False)[2][0] if len(v) > 1 else np.eye(3)[2]
    t = offsets @ axis
    radial = np.linalg.norm(offsets - np.outer(t, axis), axis=1)
    radius = float(radial.max())
    slack = np.sqrt(np.maximum(radius**2 - radial**2, 0.0))
    t_end = float((t - slack).max())
    t_start = float((t + slack).min())
    if t_end < t_start:
        t_start = t_end = (t_start + t_end) / 2
        radius = float(np.linalg.norm(offsets - axis * t_start, axis=1).max())
    return Capsule(centre + axis * t_start, centre + axis * t_end, max(radius, 1e-4))
