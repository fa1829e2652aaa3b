"""Capsule envelopes of link meshes.

A capsule that contains every vertex of a link's collision mesh is a
conservative stand-in that coal tests in about a microsecond, where
mesh-against-mesh tests cost tens; this is what makes sampling whole
trajectories for collisions affordable. One capsule per link is loose where
a link has a bulky housing at one end and a thin tube after it (the UR upper
arm's radius would be set by its shoulder housing all along), so a link may
get up to three capsules, each holding whole triangles of its mesh: every
triangle lies inside one convex capsule, so their union covers the surface.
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
    """The least-volume capsule along one of the vertices' principal axes that just
    contains all of them.

    For each axis, the radius is the largest distance from it; the segment is
    then as short as that radius allows, each end set by the vertex that needs
    it most. A short fat housing is best enclosed along its minor axis, a tube
    along its major one, so all three axes are tried.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if len(v) == 0:
        raise ValueError("cannot enclose an empty mesh")
    centre = v.mean(axis=0)
    offsets = v - centre
    axes = np.linalg.svd(offsets, full_matrices=False)[2] if len(v) > 2 else np.eye(3)
    candidates = [_along(centre, offsets, axis) for axis in axes]
    return min(candidates, key=capsule_volume)


def _along(centre: FloatArray, offsets: FloatArray, axis: FloatArray) -> Capsule:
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


_EXTRA_CAPSULE_COST = 0.15
"""Relative volume an extra capsule must save to be worth its extra collision pairs."""


def capsule_volume(capsule: Capsule) -> float:
    r = capsule.radius
    return float(np.pi * r * r * capsule.length + 4.0 / 3.0 * np.pi * r**3)


def enclosing_capsules(
    vertices: npt.ArrayLike, triangles: npt.ArrayLike, max_count: int = 3
) -> list[Capsule]:
    """Up to ``max_count`` capsules whose union holds every triangle of the mesh whole.

    Triangles are split by where their centroid falls along the mesh's
    principal axis into equal bins; each bin gets the enclosing capsule of its
    triangles' vertices. The count with the least volume, each extra capsule
    charged ``_EXTRA_CAPSULE_COST``, wins.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    tris = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if len(tris) == 0:
        return [enclosing_capsule(v)]
    centre = v.mean(axis=0)
    axis = np.linalg.svd(v - centre, full_matrices=False)[2][0]
    t = (v[tris].mean(axis=1) - centre) @ axis
    best: list[Capsule] = [enclosing_capsule(v[np.unique(tris)])]
    best_cost = capsule_volume(best[0])
    for count in range(2, max_count + 1):
        edges = np.linspace(t.min(), t.max(), count + 1)
        bins = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, count - 1)
        capsules = [
            enclosing_capsule(v[np.unique(tris[bins == b])])
            for b in range(count)
            if np.any(bins == b)
        ]
        cost = sum(capsule_volume(c) for c in capsules) * (1 + _EXTRA_CAPSULE_COST * (count - 1))
        if cost < best_cost:
            best, best_cost = capsules, cost
    return best
