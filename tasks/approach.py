"""The directions the free gripper tries to approach a point on the hanging towel from.

From behind the towel towards the camera first: the fingers then close across
the cloth without the arm coming between the camera and the towel.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from unfold_towel.geometry import FloatArray, view_axes


def approach_directions(point: npt.ArrayLike, camera_xyz: npt.ArrayLike) -> list[FloatArray]:
    towards, lateral = view_axes(point, camera_xyz)
    down = np.array([0.0, 0.0, -1.0])
    raw = [towards, towards + 0.6 * lateral, towards - 0.6 * lateral, towards + 0.6 * down]
    raw += [lateral, -lateral, down]
    return [r / np.linalg.norm(r) for r in raw]
