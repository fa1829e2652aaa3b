"""Simulated frames: reproducible from the seed, and ground truth consistent with geometry."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.geometry import invert_pose, transform_points
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.robots.sim.physics_source import physics_frame


def test_same_seed_same_frame(config: CellConfig) -> None:
    a, b = layered_frame(config, 11), layered_frame(config, 11)
    np.testing.assert_array_equal(a.frame.depth_m, b.frame.depth_m)
    np.testing.assert_array_equal(a.truth.towel_ab, b.truth.towel_ab)
    assert not np.array_equal(a.frame.depth_m, layered_frame(config, 12).frame.depth_m)


@pytest.mark.parametrize("seed", range(6))
def test_layered_truth_is_consistent_with_the_geometry(config: CellConfig, seed: int) -> None:
    sim = layered_frame(config, seed)
    truth = sim.truth
    w, h = truth.towel_size_m
    ab = truth.towel_ab[truth.towel_mask]
    assert len(ab) > 5000
    assert ab[:, 0].min() > -0.005
    assert ab[:, 0].max() < w + 0.005
    assert ab[:, 1].min() > -0.005
    assert ab[:, 1].max() < h + 0.005
    # The corners' towel coordinates are the corners, and their points project to their pixels.
    corners = {c.name: c for c in truth.corners}
    assert corners["held"].towel_ab == (0.0, 0.0)
    assert corners["opposite"].towel_ab == pytest.approx((w, h))
    intrinsics = sim.frame.intrinsics
    base_to_camera = invert_pose(sim.frame.camera_in_base)
    for corner in truth.corners:
        point = transform_points(base_to_camera, np.array(corner.position_in_base))
        assert intrinsics.project(point)[0] == pytest.approx(corner.pixel, abs=1e-6)
        assert corner.pixel is not None
        if corner.visible and corner.name != "held":
            u, v = np.round(np.array(corner.pixel)).astype(int)
            patch = truth.towel_ab[v - 4 : v + 5, u - 4 : u + 5].reshape(-1, 2)
            patch = patch[np.isfinite(patch[:, 0])]
            assert np.min(np.linalg.norm(patch - corner.towel_ab, axis=1)) < 0.02
    # The held corner sits at the gripper.
    assert corners["held"].pixel == pytest.approx(truth.gripper_pixel, abs=1.0)
    # Edges: their 3D points project onto their pixels, and lie on seen towel or its border.
    for edge in truth.edges:
        np.testing.assert_allclose(
            intrinsics.project(edge.points_in_camera), edge.pixels, atol=1e-6
        )
        middle = np.round(edge.pixels.mean(axis=0)).astype(int)
        window = truth.towel_mask[middle[1] - 2 : middle[1] + 3, middle[0] - 2 : middle[0] + 3]
        assert window.any()
    # Visible towel pixels have valid depth near the rendered surface (noise, no gross error).
    depth = sim.frame.depth_m
    seen = truth.towel_mask & (depth > 0)
    assert seen.sum() > 0.8 * truth.towel_mask.sum()


def test_layered_frames_have_folds_layers_and_junctions(config: CellConfig) -> None:
    folded = [layered_frame(config, s).truth for s in range(30)]
    multi = [t for t in folded if len(t.layers) > 1]
    assert len(multi) >= 10
    for truth in multi:
        assert any(e.kind == "fold" for e in truth.edges)
        assert len(truth.junctions) >= 3
        areas = sum(abs(_area(layer.polygon_ab)) for layer in truth.layers)
        w, h = truth.towel_size_m
        assert areas == pytest.approx(w * h, rel=0.02)  # folding keeps the cloth (but slivers)


def _area(polygon: np.ndarray) -> float:
    x, y = polygon.T
    return float(0.5 * (x @ np.roll(y, -1) - y @ np.roll(x, -1)))


def test_physics_frame_is_reproducible_and_consistent(config: CellConfig) -> None:
    a = physics_frame(config, 5, spacing_m=0.05)
    b = physics_frame(config, 5, spacing_m=0.05)
    np.testing.assert_array_equal(a.frame.depth_m, b.frame.depth_m)
    truth = a.truth
    corners = {c.name: c for c in truth.corners}
    assert corners["held"].pixel == pytest.approx(truth.gripper_pixel, abs=12.0)
    assert truth.towel_mask.sum() > 3000
    assert corners["opposite"].position_in_base[2] < corners["held"].position_in_base[2] - 0.3
    # True edges from the rendered towel coordinates: outline pixels show the border.
    assert truth.edges
    assert len(truth.junctions) >= 2
    w, h = truth.towel_size_m
    for edge in (e for e in truth.edges if e.kind == "outline"):
        for u, v in np.round(edge.pixels).astype(int):
            window = truth.towel_ab[max(v - 2, 0) : v + 3, max(u - 2, 0) : u + 3].reshape(-1, 2)
            window = window[np.isfinite(window[:, 0])]
            border = np.minimum.reduce(
                [window[:, 0], w - window[:, 0], window[:, 1], h - window[:, 1]]
            )
            assert border.min() < 0.05
    np.testing.assert_array_equal(truth.junctions, b.truth.junctions)
