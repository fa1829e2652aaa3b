"""The plane the towel hangs in, with its diagonal as the vertical axis.

Held by one corner, a towel hangs with its diagonal from the grasp point
to the lowest point, the opposite corner (Section III-B). Layers are
compared in this plane: x across to the camera's right, y down the diagonal,
origin at the grasp point, metres. Measuring in the plane rather than in the
image keeps lengths and angles true when the towel turns away from the camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from unfold_towel.errors import TopologyError
from unfold_towel.geometry import FloatArray

MIN_DIAGONAL_M = 0.05


@dataclass(frozen=True)
class HangPlane:
    origin_camera_m: FloatArray
    """(3,) the grasp point."""
    across: FloatArray
    """(3,) unit x axis in the camera frame, towards the image's right."""
    down: FloatArray
    """(3,) unit y axis in the camera frame: from the grasp point to the lowest point."""

    def to_plane(self, points_camera_m: FloatArray) -> FloatArray:
        """(n, 3) camera points to (n, 2) plane coordinates, projected along the normal."""
        offset = np.asarray(points_camera_m, dtype=np.float64).reshape(-1, 3) - self.origin_camera_m
        return np.stack([offset @ self.across, offset @ self.down], axis=1)


def hang_plane(grasp: FloatArray, lowest: FloatArray, surface: FloatArray) -> HangPlane:
    """The plane through the diagonal that best fits ``surface``, (n, 3) towel points.

    The across axis is the direction, square to the diagonal, in which the
    surface spreads most; a towel seen edge-on would leave it undefined, and
    then the camera's own x axis stands in.
    """
    diagonal = np.asarray(lowest, dtype=np.float64) - grasp
    length = float(np.linalg.norm(diagonal))
    if length < MIN_DIAGONAL_M:
        raise TopologyError(
            f"the lowest junction is only {length * 100:.1f} cm from the grasp point: "
            "no hanging towel to analyse"
        )
    down = diagonal / length
    lateral = np.asarray(surface, dtype=np.float64).reshape(-1, 3) - grasp
    lateral = lateral - np.outer(lateral @ down, down)
    camera_x = np.array([1.0, 0.0, 0.0])
    across = camera_x - (camera_x @ down) * down
    if len(lateral) >= 3 and np.ptp(lateral @ across) > 0.02:
        # Uncentred: the plane passes through the grasp point, whatever side the towel is on.
        _, _, vt = np.linalg.svd(lateral, full_matrices=False)
        across = vt[0] - (vt[0] @ down) * down
    across /= np.linalg.norm(across)
    if across[0] < 0.0:
        across = -across
    return HangPlane(origin_camera_m=np.asarray(grasp, dtype=np.float64), across=across, down=down)
