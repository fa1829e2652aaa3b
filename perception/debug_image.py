"""A picture of the features, like the seed paper's Figs. 1 to 3, for people to check.

Returns an image; writing it is the caller's business (this room does no I/O).
"""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt
from unfold_towel.perception.features import EdgeClass, EdgeKind, TowelFeatures

BGR = {
    EdgeClass.VERTICAL: (255, 140, 0),
    EdgeClass.LEFT: (60, 200, 60),
    EdgeClass.RIGHT: (40, 40, 230),
    EdgeClass.HORIZONTAL: (220, 0, 220),
}
JUNCTION_BGR = (0, 230, 255)
GRASP_BGR = (255, 255, 255)
TARGET_BGR = (40, 40, 255)
SCALE = 2


def draw_features(
    depth_m: npt.NDArray[np.float32],
    features: TowelFeatures,
    target: tuple[float, float] | None = None,
) -> npt.NDArray[np.uint8]:
    """Depth in grey (near is bright), edges coloured by class, folds drawn thick,
    junctions as squares, the grasp point as a ringed cross, and ``target`` (the pixel
    the next grasp aims at, if any) as a red X; at twice the frame's size."""
    seen = depth_m > 0
    grey = np.zeros(depth_m.shape, dtype=np.uint8)
    if seen.any():
        near, far = np.percentile(depth_m[seen], [1, 99])
        span = max(float(far - near), 1e-3)
        grey[seen] = np.clip(235 - (depth_m[seen] - near) / span * 200, 20, 235).astype(np.uint8)
    image = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    image = cv2.resize(image, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)

    def at(p: npt.ArrayLike) -> tuple[int, int]:
        q = np.round(np.asarray(p, dtype=float) * SCALE).astype(int)
        return int(q[0]), int(q[1])

    for edge in features.edges:
        points = np.array([at(p) for p in edge.pixels], dtype=np.int32).reshape(-1, 1, 2)
        thickness = 4 if edge.kind is EdgeKind.FOLD else 2
        cv2.polylines(image, [points], False, BGR[edge.edge_class], thickness, cv2.LINE_AA)
        if edge.reaches_grasp:
            cv2.line(image, at(edge.upper), at(features.grasp_pixel), BGR[edge.edge_class], 1)
    for junction in features.junctions:
        u, v = at(junction.pixel)
        cv2.rectangle(image, (u - 6, v - 6), (u + 6, v + 6), JUNCTION_BGR, 2)
    g = at(features.grasp_pixel)
    cv2.circle(image, g, 10, GRASP_BGR, 2, cv2.LINE_AA)
    cv2.drawMarker(image, g, GRASP_BGR, cv2.MARKER_CROSS, 14, 2)
    if target is not None:
        cv2.drawMarker(image, at(target), TARGET_BGR, cv2.MARKER_TILTED_CROSS, 18, 3)
    y = 24
    for edge_class, colour in BGR.items():
        cv2.putText(image, edge_class.value, (12, y), cv2.FONT_HERSHEY_SIMPLEX, 0.6, colour, 2)
        y += 22
    cv2.putText(
        image,
        "thick: fold   square: junction   ring: grasp   red X: target",
        (12, y),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.5,
        GRASP_BGR,
        1,
    )
    result: npt.NDArray[np.uint8] = image.astype(np.uint8, copy=False)
    return result
