"""A picture of the analysis, like the seed paper's Figs. 4 and 8, for people to check:
the towel coloured by its estimated towel coordinates, layer outlines, edges coloured by
their side of the unfolded towel, the grasp target and any regrasp.

Returns an image; writing it is the caller's business (this room does no I/O).
"""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt
from unfold_towel.topology.result import TopologyResult

LABEL_BGR = {
    "upper": (40, 40, 230),
    "left": (60, 200, 60),
    "right": (0, 200, 230),
    "lower": (230, 120, 30),
    "fold": (220, 0, 220),
}
WHITE = (255, 255, 255)
SCALE = 2


def draw_topology(
    depth_m: npt.NDArray[np.float32],
    result: TopologyResult,
    towel_xy_m: npt.NDArray[np.float32],
) -> npt.NDArray[np.uint8]:
    """At twice the frame's size; ``towel_xy_m`` is the (h, w, 2) per-pixel estimate."""
    a = result.analysis
    width, height = a.best.size_m
    grey = np.where(depth_m > 0, 60, 0).astype(np.uint8)
    image = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    on = np.isfinite(towel_xy_m[..., 0])
    if on.any():
        # Towel x in red, y in green: a smooth ramp where the mapping is right.
        x = np.clip(towel_xy_m[..., 0] / max(width, 1e-3), 0, 1)
        y = np.clip(towel_xy_m[..., 1] / max(height, 1e-3), 0, 1)
        image[on, 2] = (40 + 200 * x[on]).astype(np.uint8)
        image[on, 1] = (40 + 200 * y[on]).astype(np.uint8)
        image[on, 0] = 60
    image = cv2.resize(image, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)

    def at(p: npt.ArrayLike) -> tuple[int, int]:
        q = np.round(np.asarray(p, dtype=float) * SCALE).astype(int)
        return int(q[0]), int(q[1])

    for k, layer in enumerate(a.layers):
        outline = np.array([at(a.graph.pixels[n]) for n in layer.nodes], np.int32)
        cv2.polylines(image, [outline.reshape(-1, 1, 2)], True, WHITE, 1, cv2.LINE_AA)
        centre = at(a.graph.pixels[list(layer.nodes)].mean(axis=0))
        how = a.best.placements[k].how.replace("_", " ")
        cv2.putText(image, f"L{k + 1} {how}", centre, cv2.FONT_HERSHEY_SIMPLEX, 0.5, WHITE, 1)
    for index, label in a.edge_labels(a.best).items():
        points = np.array([at(p) for p in a.features.edges[index].pixels], np.int32)
        cv2.polylines(image, [points.reshape(-1, 1, 2)], False, LABEL_BGR[label], 3, cv2.LINE_AA)
    if result.grasp is not None:
        g = at(result.grasp.pixel)
        cv2.circle(image, g, 12, WHITE, 2, cv2.LINE_AA)
        cv2.drawMarker(image, g, WHITE, cv2.MARKER_TILTED_CROSS, 16, 2)
    if result.regrasp is not None:
        cv2.drawMarker(image, at(result.regrasp.pixel), WHITE, cv2.MARKER_DIAMOND, 20, 2)
    row = 24
    for label, colour in LABEL_BGR.items():
        cv2.putText(image, label, (12, row), cv2.FONT_HERSHEY_SIMPLEX, 0.6, colour, 2)
        row += 22
    cv2.putText(
        image,
        f"towel {width:.2f} x {height:.2f} m   X: grasp   diamond: regrasp",
        (12, row),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.5,
        WHITE,
        1,
    )
    result_image: npt.NDArray[np.uint8] = image.astype(np.uint8, copy=False)
    return result_image
