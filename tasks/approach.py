"""The directions the free gripper tries to approach a point on the hanging towel from.

From behind the towel towards the camera first: the fingers then close across
the cloth without the arm coming between the camera and the towel. From below
last, pointing up: cloth hanging within a side's length below the holder, as a
small towel's neighbouring corners do, is often out of reach from behind or
above, the free arm's forearm and wrist coming within clearance of the holder's
gripper or arm; pointing up, the free arm keeps below it. On development seed 2871
(`unfold-towel --config configs/robot.yaml --seed 2871` at 917be14), none of the
9 candidates of the hang after the handover could be reached from the first
seven directions, the first of them a neighbouring corner; it, and 3 of the next
5, could from below. The task carried and turned the towel instead, and lost the
corner. Not from below and to the side: on the scenario test's seed 3 that reached a
corner no other direction could, and the corner, held tilted, twisted the towel.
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
    raw += [towards - 0.6 * down, -down]
    return [r / np.linalg.norm(r) for r in raw]
