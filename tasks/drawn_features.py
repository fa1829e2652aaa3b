"""Features from a line drawing: the seed paper's hand-supplied features.

Its worked cases (Figs. 4 to 8) become tests from drawings of named points
and the edges between them, and topology's cost on many layers is timed on a
drawn fan. Points are placed on a level camera's image at a given depth; a
point lying on another edge's interior is a junction of that edge too, as
where a nearer layer's edge ends against it.
"""

from __future__ import annotations

import math

import numpy as np
from unfold_towel.geometry import CameraIntrinsics, point_segment_distance
from unfold_towel.perception.assembly import classify
from unfold_towel.perception.features import Edge, EdgeKind, Junction, TowelFeatures
from unfold_towel.perception.params import PerceptionParams

DOWN = np.array([0.0, 1.0])
CLASS_TOLERANCE_DEG = PerceptionParams().class_tolerance_deg
DRAWING_CAMERA = CameraIntrinsics(640, 480, 525.0, 525.0, 319.5, 239.5)
DRAWING_DEPTH_M = 1.5
GRASP = "G"
ON_EDGE_PX = 1.0


def drawn_features(
    points: dict[str, tuple[float, float]],
    edges: list[tuple[str, str, str]],
    depth_m: dict[str, float] | None = None,
) -> TowelFeatures:
    """``edges`` as (from, to, "outline" or "fold"); ``points`` must name the grasp "G".

    ``depth_m`` moves named points nearer (a flap in front) from the 1.5 m default.
    """
    depth_m = depth_m or {}
    pixel = {name: np.array(p, dtype=np.float64) for name, p in points.items()}
    point = {
        name: DRAWING_CAMERA.deproject(p[None], depth_m.get(name, DRAWING_DEPTH_M))[0]
        for name, p in pixel.items()
    }
    built = []
    for a, b, kind in edges:
        upper, lower = (a, b) if pixel[a][1] <= pixel[b][1] else (b, a)
        built.append(
            Edge(
                pixels=np.stack([pixel[upper], pixel[lower]]),
                points_camera_m=np.stack([point[upper], point[lower]]),
                edge_class=classify(pixel[lower] - pixel[upper], DOWN, CLASS_TOLERANCE_DEG),
                kind=EdgeKind(kind),
                silhouette=False,
                confidence=1.0,
                reaches_grasp=GRASP in (a, b),
            )
        )
    junctions = []
    for name in points:
        if name == GRASP:
            continue
        incident = tuple(
            i
            for i, (a, b, _) in enumerate(edges)
            if name in (a, b)
            or point_segment_distance(pixel[name], pixel[a], pixel[b]) <= ON_EDGE_PX
        )
        if len(incident) >= 2:
            p = point[name]
            junctions.append(
                Junction(
                    pixel=(float(pixel[name][0]), float(pixel[name][1])),
                    point_camera_m=(float(p[0]), float(p[1]), float(p[2])),
                    edges=incident,
                )
            )
    g = point[GRASP]
    return TowelFeatures(
        edges=tuple(built),
        junctions=tuple(junctions),
        grasp_pixel=(float(pixel[GRASP][0]), float(pixel[GRASP][1])),
        grasp_point_camera_m=(float(g[0]), float(g[1]), float(g[2])),
        image_size=(DRAWING_CAMERA.width_in_pixels, DRAWING_CAMERA.height_in_pixels),
        towel_pixels=0,
    )


def fan_features(layers: int) -> TowelFeatures:
    """``layers`` thin triangles hanging from the grasp point side by side, sharing no
    edge: every one but the diagonal has two placements to choose from, the worst
    case for the enumeration."""
    points: dict[str, tuple[float, float]] = {GRASP: (320.0, 40.0)}
    edges: list[tuple[str, str, str]] = []
    spread = math.radians(50.0)
    for k in range(layers):
        centre = -spread + 2 * spread * (k + 0.5) / layers
        half = 0.8 * spread / layers
        length = 380.0 - 120.0 * abs(centre) / spread
        for side, angle in (("a", centre - half), ("b", centre + half)):
            reach = length * (1.0 if side == "a" else 0.93)
            points[f"{k}{side}"] = (320.0 + reach * math.sin(angle), 40.0 + reach * math.cos(angle))
            edges.append((GRASP, f"{k}{side}", "outline"))
        edges.append((f"{k}a", f"{k}b", "outline"))
    return drawn_features(points, edges)


def flapped_features(layers: int) -> TowelFeatures:
    """A towel hung by a corner with ``layers - 1`` small flaps folded over its outline,
    each along its own fold: many layers, each placed by its folding axis, as a much
    folded towel is."""
    width, height, scale = 0.5, 0.75, 350.0
    alpha = math.atan2(height, width)
    right = (math.sin(alpha), math.cos(alpha))
    left = (-math.cos(alpha), math.sin(alpha))
    corners = [
        (0.0, 0.0),
        (width * right[0], width * right[1]),
        (width * right[0] + height * left[0], width * right[1] + height * left[1]),
        (height * left[0], height * left[1]),
    ]
    flaps = layers - 1
    per_side = [flaps // 4 + (k < flaps % 4) for k in range(4)]
    points: dict[str, tuple[float, float]] = {}
    edges: list[tuple[str, str, str]] = []
    names: list[str] = []
    for side, count in enumerate(per_side):
        start, stop = corners[side], corners[(side + 1) % 4]
        names.append("G" if side == 0 else f"c{side}")
        dx, dy = stop[0] - start[0], stop[1] - start[1]
        for k in range(count):
            # A flap: the stretch [s, t] of this side folded inwards over its chord.
            s, t = (k + 0.25) / (count + 0.5), (k + 0.75) / (count + 0.5)
            p = (start[0] + s * dx, start[1] + s * dy)
            q = (start[0] + t * dx, start[1] + t * dy)
            depth = 0.3 * (t - s) * math.hypot(dx, dy)
            normal = (-dy, dx)
            length = math.hypot(*normal)
            # Cut the outline at p and q, the flap's tip folded in towards the centre.
            tip = (
                (p[0] + q[0]) / 2 + depth * normal[0] / length,
                (p[1] + q[1]) / 2 + depth * normal[1] / length,
            )
            name = f"s{side}f{k}"
            points[f"{name}p"], points[f"{name}q"], points[f"{name}t"] = p, q, tip
            names += [f"{name}p", f"{name}q"]
            edges += [
                (f"{name}p", f"{name}t", "outline"),
                (f"{name}t", f"{name}q", "outline"),
            ]
    for name, corner in zip(("G", "c1", "c2", "c3"), corners, strict=True):
        points[name] = corner
    for a, b in zip(names, [*names[1:], names[0]], strict=True):
        kind = "fold" if a.endswith("p") and b.endswith("q") else "outline"
        edges.append((a, b, kind))
    pixels = {n: (320.0 + scale * x, 40.0 + scale * y) for n, (x, y) in points.items()}
    return drawn_features(pixels, edges)
