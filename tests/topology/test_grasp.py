"""The grasp target on realistic frames, and the regrasp when no corner is in view."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.tasks.hold import grasp_from_cell
from unfold_towel.tasks.truth_features import canonical_towel
from unfold_towel.topology.result import infer_topology

from tests.conftest import Detect
from tests.topology.drawings import along, drawing, rectangle


@pytest.mark.parametrize("seed", [0, 1, 3, 8])
def test_target_is_a_visible_corner_next_to_the_held_one(
    config: CellConfig, detect: Detect, seed: int
) -> None:
    simulated = layered_frame(config, seed)
    truth = simulated.truth
    result = infer_topology(detect(simulated.frame))
    target = result.grasp
    assert target is not None
    assert result.regrasp is None
    corners = [c for c in truth.corners if c.name.startswith("neighbour") and c.visible]
    assert corners, "the seeds are chosen with a neighbouring corner in view"
    nearest = min(np.hypot(*np.subtract(c.pixel, target.pixel)) for c in corners if c.pixel)
    assert nearest < 12.0  # pixels: 3.4 cm at 1.5 m
    assert target.distance_to_corner_m < 0.03
    assert 0.0 < target.confidence <= 1.0
    approach = np.asarray(target.approach)
    assert np.linalg.norm(approach) == pytest.approx(1.0)
    assert approach[2] > 0.5  # into the towel, away from the camera
    # Its towel coordinates agree with the truth's, in topology's frame.
    swap, _ = canonical_towel(truth)
    u, v = (round(x) for x in target.pixel)
    window = truth.towel_ab[v - 3 : v + 4, u - 3 : u + 4].reshape(-1, 2)
    window = window[np.isfinite(window[:, 0])] @ swap.T
    assert np.min(np.linalg.norm(window - target.towel_coords_m, axis=1)) < 0.04


def test_point_the_gripper_cannot_reach_is_not_a_target(config: CellConfig, detect: Detect) -> None:
    """Within 6 cm of gripper A there is no target, even on the upper side's outline."""
    simulated = layered_frame(config, 0)
    result = infer_topology(detect(simulated.frame))
    _, point = grasp_from_cell(config, simulated.frame.camera_in_base)
    assert result.grasp is not None
    assert np.linalg.norm(np.subtract(result.grasp.point_camera_m, point)) >= 0.06


def test_regrasp_when_both_corners_next_to_the_held_one_are_folded_away() -> None:
    p = rectangle()
    # Both side corners folded behind along lines cutting them off: the silhouette shows
    # folds where the corners were, and only the opposite corner is a corner in view.
    p["P"], p["Q"] = along(p["G"], p["U"], 0.45), along(p["U"], p["L"], 0.55)
    p["P2"], p["Q2"] = along(p["G"], p["S"], 0.45), along(p["S"], p["L"], 0.55)
    edges = [
        ("G", "P", "outline"),
        ("P", "Q", "fold"),
        ("Q", "L", "outline"),
        ("G", "P2", "outline"),
        ("P2", "Q2", "fold"),
        ("Q2", "L", "outline"),
    ]
    features = drawing(p, edges)
    result = infer_topology(features)
    assert result.regrasp is not None
    lowest = max(j.pixel[1] for j in features.junctions)
    assert result.regrasp.pixel[1] == pytest.approx(lowest)
    assert "lowest point" in result.regrasp.reason
    width, height = result.analysis.best.size_m
    assert result.regrasp.towel_coords_m == pytest.approx((width, height))
