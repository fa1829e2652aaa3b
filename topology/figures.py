"""The report's pictures of the analysis, after the seed paper's Figs. 4 and 8.

:func:`layers_figure` is Fig. 4: the hanging view split into its layers, each
filled and named. :func:`layout_figure` is Fig. 8: the winning configuration's
layers laid out on the unfolded towel beside the runner-up's, so a person sees
what the ranking chose between; the grasp is marked on both. Images only; the
caller writes them (this room does no I/O).
"""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt
from unfold_towel.geometry import FloatArray
from unfold_towel.topology.analysis import Analysis
from unfold_towel.topology.configuration import Configuration
from unfold_towel.topology.grasp import GraspTarget
from unfold_towel.topology.surface import towel_coordinates

SCALE = 2
PANEL_PX = 420
MARGIN_PX = 50
WHITE = (255, 255, 255)
GRASP_BGR = (40, 40, 255)
PALETTE = (
    (230, 160, 60),
    (80, 200, 80),
    (60, 160, 240),
    (200, 90, 200),
    (60, 220, 220),
    (160, 120, 60),
    (120, 60, 220),
    (200, 200, 90),
)
"""Per layer (BGR), the same in both figures, so L3 is L3 in each."""

Image = npt.NDArray[np.uint8]


def layer_colour(k: int) -> tuple[int, int, int]:
    return PALETTE[k % len(PALETTE)]


def layers_figure(
    depth_m: npt.NDArray[np.float32], analysis: Analysis, grasp: GraspTarget | None
) -> Image:
    """The frame in grey with each layer filled (translucent), outlined and named
    ("L2 triangle"), the junctions as dots and the chosen grasp as a red cross."""
    grey = np.where(depth_m > 0, 90, 20).astype(np.uint8)
    base = cv2.resize(
        cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR),
        None,
        fx=SCALE,
        fy=SCALE,
        interpolation=cv2.INTER_NEAREST,
    )
    fill = base.copy()
    graph = analysis.graph
    outlines = [
        (np.asarray(graph.pixels[list(layer.nodes)]) * SCALE).round().astype(np.int32)
        for layer in analysis.layers
    ]
    for k, outline in enumerate(outlines):
        cv2.fillPoly(fill, [outline.reshape(-1, 1, 2)], layer_colour(k))
    image: Image = cv2.addWeighted(fill, 0.45, base, 0.55, 0.0).astype(np.uint8)
    for k, (outline, layer) in enumerate(zip(outlines, analysis.layers, strict=True)):
        cv2.polylines(image, [outline.reshape(-1, 1, 2)], True, layer_colour(k), 2, cv2.LINE_AA)
        centre = outline.mean(axis=0)
        _label(image, f"L{k + 1} {layer.shape}", (int(centre[0]), int(centre[1])))
    for pixel in graph.pixels:
        cv2.circle(image, _at(pixel, SCALE), 4, WHITE, -1, cv2.LINE_AA)
    if grasp is not None:
        _grasp_mark(image, _at(grasp.pixel, SCALE))
    _label(image, f"{len(analysis.layers)} layers   dots: junctions   X: grasp", (12, 24))
    return image


def layout_figure(analysis: Analysis, grasp: GraspTarget | None) -> Image:
    """Two panels: rank 1 and rank 2 (or a note that there is none), each the unfolded
    towel with its layers where that configuration places them, the held corner and
    the two neighbouring corners named, and the grasp where that configuration maps it."""
    configurations = analysis.configurations
    panels = [_panel(analysis, configurations[0], 1, grasp)]
    if len(configurations) > 1:
        panels.append(_panel(analysis, configurations[1], 2, grasp))
    else:
        empty = np.full((PANEL_PX + 2 * MARGIN_PX, PANEL_PX + 2 * MARGIN_PX, 3), 30, np.uint8)
        _label(empty, "no runner-up: one configuration", (MARGIN_PX, MARGIN_PX))
        panels.append(empty)
    return np.concatenate(panels, axis=1)


def _panel(
    analysis: Analysis, configuration: Configuration, rank: int, grasp: GraspTarget | None
) -> Image:
    width, height = configuration.size_m
    scale = PANEL_PX / max(width, height, 1e-3)
    size = PANEL_PX + 2 * MARGIN_PX
    image = np.full((size, size, 3), 30, dtype=np.uint8)

    def at(xy: npt.ArrayLike) -> tuple[int, int]:
        p = np.asarray(xy, dtype=float) * scale + MARGIN_PX
        return round(p[0]), round(p[1])

    cv2.rectangle(image, at((0, 0)), at((width, height)), WHITE, 2)
    cv2.line(image, at((0, 0)), at((width, height)), (110, 110, 110), 1, cv2.LINE_AA)
    fill = image.copy()
    polygons = [analysis.layer_polygon_m(configuration, k) for k in range(len(analysis.layers))]
    for k, polygon in enumerate(polygons):
        points = np.array([at(p) for p in polygon], np.int32).reshape(-1, 1, 2)
        cv2.fillPoly(fill, [points], layer_colour(k))
    image = cv2.addWeighted(fill, 0.5, image, 0.5, 0.0).astype(np.uint8)
    for k, polygon in enumerate(polygons):
        points = np.array([at(p) for p in polygon], np.int32).reshape(-1, 1, 2)
        cv2.polylines(image, [points], True, layer_colour(k), 2, cv2.LINE_AA)
        _label(image, f"L{k + 1}", at(polygon.mean(axis=0)))
    for name, corner in (("held", (0, 0)), ("upper", (width, 0)), ("left", (0, height))):
        cv2.circle(image, at(corner), 6, WHITE, -1, cv2.LINE_AA)
        u, v = at(corner)
        _label(image, name, (u - 20, v - 12 if corner[1] == 0 else v + 24))
    if grasp is not None:
        towel = _grasp_on_towel(analysis, configuration, grasp)
        if towel is not None:
            _grasp_mark(image, at(towel))
    tie = "  (tie)" if rank == 2 and analysis.tied else ""
    _label(
        image,
        f"rank {rank}: score {configuration.score:.2f}, {width:.2f} x {height:.2f} m{tie}",
        (12, size - 14),
    )
    return image


def _grasp_on_towel(
    analysis: Analysis, configuration: Configuration, grasp: GraspTarget
) -> FloatArray | None:
    """Where ``configuration`` puts the grasp pixel on the unfolded towel: the same
    per-pixel mapping the analysis uses, on that one pixel."""
    width, height = analysis.features.image_size
    u, v = (round(c) for c in grasp.pixel)
    if not (0 <= u < width and 0 <= v < height):
        return None
    mask = np.zeros((height, width), dtype=bool)
    mask[v, u] = True
    points = np.zeros((height, width, 3))
    points[v, u] = grasp.point_camera_m
    towel = towel_coordinates(analysis, configuration, points, mask)[v, u]
    return None if not np.all(np.isfinite(towel)) else np.asarray(towel, dtype=np.float64)


def _at(pixel: npt.ArrayLike, scale: float) -> tuple[int, int]:
    p = np.round(np.asarray(pixel, dtype=float) * scale).astype(int)
    return int(p[0]), int(p[1])


def _grasp_mark(image: Image, at: tuple[int, int]) -> None:
    cv2.circle(image, at, 13, GRASP_BGR, 2, cv2.LINE_AA)
    cv2.drawMarker(image, at, GRASP_BGR, cv2.MARKER_TILTED_CROSS, 18, 3)


def _label(image: Image, text: str, at: tuple[int, int]) -> None:
    cv2.putText(image, text, at, cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(image, text, at, cv2.FONT_HERSHEY_SIMPLEX, 0.5, WHITE, 1, cv2.LINE_AA)
