"""Towel coordinates for every visible pixel, against the simulator's exact ones."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.tasks.truth_features import canonical_towel
from unfold_towel.topology.result import infer_topology
from unfold_towel.topology.surface import front_order, towel_coordinates

from tests.conftest import Detect


@pytest.mark.parametrize("seed", [2, 7, 20])
def test_towel_coordinates_of_visible_pixels(config: CellConfig, detect: Detect, seed: int) -> None:
    simulated = layered_frame(config, seed)
    frame, truth = simulated.frame, simulated.truth
    result = infer_topology(detect(frame))
    mask = truth.towel_mask & (frame.depth_m > 0)
    estimate = towel_coordinates(
        result.analysis, result.analysis.best, frame.points_camera_m(), mask
    )
    assert np.all(np.isfinite(estimate[mask]))
    assert np.all(np.isnan(estimate[~mask]))
    swap, _ = canonical_towel(truth)
    error = np.linalg.norm(estimate[mask] - truth.towel_ab[mask] @ swap.T, axis=1)
    assert np.median(error) < 0.02
    assert np.mean(error < 0.05) > 0.9


def test_a_flap_over_the_diagonal_layer_is_in_front(config: CellConfig, detect: Detect) -> None:
    # Seed 20 folds a flap over the front of the towel.
    result = infer_topology(detect(layered_frame(config, 20).frame))
    analysis = result.analysis
    assert len(analysis.layers) >= 2
    assert front_order(analysis)[0] == analysis.diagonal_layer
