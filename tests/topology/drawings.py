"""The seed paper's worked cases as drawings: a towel hung by a corner, folded by hand.

Coordinates are in the hang plane (x to the camera's right, y down, metres,
origin at the grasp point) and become pixels of the drawing camera, a level
camera 1.5 m away (350 px per metre). Folds are mirror images across a line,
as folding a flat towel makes them.
"""

from __future__ import annotations

import math

from unfold_towel.perception.features import TowelFeatures
from unfold_towel.tasks.drawn_features import drawn_features

PX_PER_M = 350.0
GRASP_PX = (320.0, 60.0)
WIDTH_M, HEIGHT_M = 0.4, 0.6
"""The towel: its upper side (the shorter) leaves the grasp point to the image's right."""

Point = tuple[float, float]


def rectangle() -> dict[str, Point]:
    """The hanging towel's corners: G held, U at the end of the upper side, S at the end
    of the left side, L the opposite corner, lowest."""
    alpha = math.atan2(HEIGHT_M, WIDTH_M)  # the upper side's angle from the diagonal
    right = (math.sin(alpha), math.cos(alpha))
    left = (-math.cos(alpha), math.sin(alpha))
    u = (WIDTH_M * right[0], WIDTH_M * right[1])
    s = (HEIGHT_M * left[0], HEIGHT_M * left[1])
    return {"G": (0.0, 0.0), "U": u, "S": s, "L": (u[0] + s[0], u[1] + s[1])}


def along(a: Point, b: Point, t: float) -> Point:
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))


def mirror(p: Point, a: Point, b: Point) -> Point:
    """``p`` folded over the line through ``a`` and ``b``."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)
    fx, fy = a[0] + t * dx, a[1] + t * dy
    return (2 * fx - p[0], 2 * fy - p[1])


def drawing(
    points: dict[str, Point],
    edges: list[tuple[str, str, str]],
    front: tuple[str, ...] = (),
) -> TowelFeatures:
    """Features of the drawing; ``front`` points lie on layers nearer the camera."""
    pixels = {
        name: (GRASP_PX[0] + PX_PER_M * x, GRASP_PX[1] + PX_PER_M * y)
        for name, (x, y) in points.items()
    }
    return drawn_features(pixels, edges, depth_m={name: 1.49 for name in front})
