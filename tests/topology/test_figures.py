"""The report's figures of Figs. 4 and 8 drawn from the paper's five-layer case."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from unfold_towel.topology.figures import (
    GRASP_BGR,
    MARGIN_PX,
    PANEL_PX,
    layer_colour,
    layers_figure,
    layout_figure,
)
from unfold_towel.topology.grasp import plan_grasp

from tests.topology.test_paper_figures import fig8


def _near(image: npt.NDArray[np.uint8], colour: tuple[int, int, int], at: npt.ArrayLike) -> bool:
    """Whether pixels of exactly ``colour`` lie within 16 px of ``at`` (u, v)."""
    v, u = np.nonzero(np.all(image == np.array(colour, np.uint8), axis=2))
    if not len(u):
        return False
    return bool(np.min(np.hypot(u - np.asarray(at)[0], v - np.asarray(at)[1])) < 16)


def _count(image: npt.NDArray[np.uint8], colour: tuple[int, int, int]) -> int:
    return int(np.all(image == np.array(colour, np.uint8), axis=2).sum())


def test_the_layers_figure_outlines_every_layer_and_marks_the_grasp() -> None:
    analysis, _ = fig8()
    grasp, _ = plan_grasp(analysis)
    assert grasp is not None
    width, height = analysis.features.image_size
    picture = layers_figure(np.full((height, width), 1.5, np.float32), analysis, grasp)
    assert picture.shape == (2 * height, 2 * width, 3)
    assert len(analysis.layers) == 5
    for k in range(len(analysis.layers)):
        assert _count(picture, layer_colour(k)) > 50, f"layer {k + 1} not drawn"
    assert _near(picture, GRASP_BGR, 2 * np.asarray(grasp.pixel))


def test_the_layout_sets_the_winner_beside_the_runner_up_with_the_grasp_on_both() -> None:
    analysis, _ = fig8()
    grasp, _ = plan_grasp(analysis)
    assert grasp is not None
    assert len(analysis.configurations) >= 2
    picture = layout_figure(analysis, grasp)
    size = PANEL_PX + 2 * MARGIN_PX
    assert picture.shape == (size, 2 * size, 3)
    winner, runner_up = picture[:, :size], picture[:, size:]
    for panel in (winner, runner_up):
        for k in range(len(analysis.layers)):
            assert _count(panel, layer_colour(k)) > 30, f"layer {k + 1} missing from a panel"
        assert _count(panel, GRASP_BGR) > 20
    width, height = analysis.best.size_m
    expected = np.asarray(grasp.towel_coords_m) * PANEL_PX / max(width, height) + MARGIN_PX
    assert _near(winner, GRASP_BGR, expected)
