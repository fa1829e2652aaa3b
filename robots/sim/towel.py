"""The simulated towel: its size and cloth, and the coordinates of points on it.

Towel coordinates are what ground truth speaks: a point's distance in metres
from the held corner along the towel's two sides, ``(a, b)`` with the held
corner at (0, 0), its neighbours at (width, 0) and (0, height) and the
opposite corner at (width, height). Perception never sees them.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from unfold_towel.geometry import FloatArray

MIN_SIDE_M = 0.3
MAX_SIDE_M = 0.9
MAX_ASPECT = 2.0


class Corner(IntEnum):
    """The towel's corners, in the grid's own (u, v) order: u along width, v along height."""

    U0_V0 = 0
    U1_V0 = 1
    U0_V1 = 2
    U1_V1 = 3

    def grid_uv(self, width_m: float, height_m: float) -> tuple[float, float]:
        return (width_m if self.value & 1 else 0.0, height_m if self.value & 2 else 0.0)


@dataclass(frozen=True)
class TowelSpec:
    """A terry towel. Defaults: 0.5 kg/m^2 and bending rigidity
    E t^3 / (12 (1 - nu^2)) = 2.5e-5 N m, the range measured for terry cloth.
    """

    width_m: float
    height_m: float
    spacing_m: float = 0.025
    areal_density_kg_m2: float = 0.5
    young_pa: float = 1.0e4
    poisson: float = 0.3
    thickness_m: float = 0.003

    def __post_init__(self) -> None:
        for name in ("width_m", "height_m", "spacing_m", "areal_density_kg_m2", "young_pa"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"towel {name} must be positive, got {value}")
        if self.spacing_m * 2 > min(self.width_m, self.height_m):
            raise ValueError(
                f"vertex spacing {self.spacing_m} m leaves fewer than three vertices "
                f"across a {min(self.width_m, self.height_m)} m side"
            )

    @classmethod
    def random(cls, rng: np.random.Generator, spacing_m: float = 0.025) -> TowelSpec:
        """Sides between 0.3 and 0.9 m, aspect ratio between 1 and 2, either way round."""
        long_side = rng.uniform(MIN_SIDE_M, MAX_SIDE_M)
        aspect = rng.uniform(1.0, min(MAX_ASPECT, long_side / MIN_SIDE_M))
        sides = (long_side, long_side / aspect)
        if rng.random() < 0.5:
            sides = sides[::-1]
        return cls(width_m=float(sides[0]), height_m=float(sides[1]), spacing_m=spacing_m)

    @property
    def mass_kg(self) -> float:
        return self.areal_density_kg_m2 * self.width_m * self.height_m

    @property
    def grid_counts(self) -> tuple[int, int]:
        """Vertices along width and height, spacing as near the nominal as the sides allow."""
        return (
            max(3, round(self.width_m / self.spacing_m) + 1),
            max(3, round(self.height_m / self.spacing_m) + 1),
        )

    def grid_uv(self) -> FloatArray:
        """(n, 2) grid coordinates of the vertices, u-major (vertex i * nv + j)."""
        nu, nv = self.grid_counts
        u, v = np.meshgrid(
            np.linspace(0.0, self.width_m, nu), np.linspace(0.0, self.height_m, nv), indexing="ij"
        )
        return np.stack([u.ravel(), v.ravel()], axis=1)

    def grid_faces(self) -> np.ndarray:
        """(f, 3) triangles of the vertex grid, two per cell."""
        nu, nv = self.grid_counts
        index = np.arange(nu * nv).reshape(nu, nv)
        a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
        c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
        return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])

    def corner_vertex(self, corner: Corner) -> int:
        nu, nv = self.grid_counts
        i = nu - 1 if corner.value & 1 else 0
        j = nv - 1 if corner.value & 2 else 0
        return i * nv + j

    def towel_coordinates(self, grid_uv: FloatArray, held: Corner) -> FloatArray:
        """Grid (u, v) to towel coordinates measured from the ``held`` corner."""
        corner = np.array(held.grid_uv(self.width_m, self.height_m))
        result: FloatArray = np.abs(grid_uv - corner)
        return result
