"""The area of towel a view shows, from its depth."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.frame import DepthFrame
from unfold_towel.perception.extent import visible_area_m2


def _sheet(config: CellConfig, turn_rad: float, dropout: float) -> tuple[DepthFrame, np.ndarray]:
    """A 0.5 m by 0.4 m sheet 1.5 m along the optical axis, turned about the image's
    vertical axis, traced per pixel; ``dropout`` of its pixels with no reading."""
    k = config.camera.camera_info.intrinsics
    u, v = np.meshgrid(np.arange(k.width_in_pixels), np.arange(k.height_in_pixels))
    rays = np.stack(
        [(u - k.cx_in_pixels) / k.fx_in_pixels, (v - k.cy_in_pixels) / k.fy_in_pixels], axis=-1
    )
    across = np.array([np.cos(turn_rad), 0.0, np.sin(turn_rad)])
    normal = np.array([-np.sin(turn_rad), 0.0, np.cos(turn_rad)])
    centre = np.array([0.0, 0.0, 1.5])
    direction = np.concatenate([rays, np.ones((*rays.shape[:2], 1))], axis=-1)
    z = (centre @ normal) / (direction @ normal)
    hit = direction * z[..., None] - centre
    mask = (np.abs(hit @ across) <= 0.25) & (np.abs(hit[..., 1]) <= 0.2)
    rng = np.random.default_rng(0)
    depth = np.where(mask & (rng.random(mask.shape) >= dropout), z, 0.0).astype(np.float32)
    frame = DepthFrame(depth, k, np.eye(4), "camera_optical", 0.0)
    return frame, mask


@pytest.mark.parametrize("dropout", [0.0, 0.2])
def test_a_sheet_face_on_shows_its_area_and_turned_its_projection(
    config: CellConfig, dropout: float
) -> None:
    """Face on, its 0.2 m^2; turned 60 degrees, half of it (cos 60), as the camera sees it
    from 1.5 m: the area compares views of one towel turned."""
    face_on = visible_area_m2(*_sheet(config, 0.0, dropout))
    turned = visible_area_m2(*_sheet(config, np.pi / 3, dropout))
    assert face_on == pytest.approx(0.2, rel=0.02)
    assert turned == pytest.approx(0.1, rel=0.03)


def test_no_cloth_shows_no_area(config: CellConfig) -> None:
    frame, mask = _sheet(config, 0.0, 0.0)
    assert visible_area_m2(frame, np.zeros_like(mask)) == 0.0
