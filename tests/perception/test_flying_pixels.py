"""Flying pixels from the sensor model at a depth step are told from the surfaces."""

from __future__ import annotations

import numpy as np
from unfold_towel.configs.cell import CellConfig
from unfold_towel.perception.flying_pixels import supported
from unfold_towel.robots.sim.sensor_noise import apply_sensor_model


def test_pixels_between_a_near_surface_and_a_far_one_are_not_supported(
    config: CellConfig,
) -> None:
    """A wall at 1.5 m over the left half, one at 2.5 m behind, and a sensor returning
    every pixel at the step between them at a depth in between."""
    camera = config.camera
    intrinsics = camera.camera_info.intrinsics
    sensor = camera.sensor.model_copy(
        update={"edge_dropout_probability": 0.0, "edge_flying_probability": 1.0}
    )
    exact = np.full((intrinsics.height_in_pixels, intrinsics.width_in_pixels), 2.5)
    exact[:, : intrinsics.width_in_pixels // 2] = 1.5
    depth = apply_sensor_model(
        exact, np.ones(exact.shape), intrinsics, sensor, np.random.default_rng(0)
    )
    flying = (depth > 1.55) & (depth < 2.45)
    surface = (depth > 0) & ~flying
    assert flying.sum() > 100  # the step's pixels, about one per row and side
    keep = supported(depth)
    # Two flying pixels beside each other seldom land close enough in depth to support
    # each other and a third; the lowest point's band and median take the odd one.
    assert keep[flying].mean() < 0.02
    assert keep[surface].mean() > 0.99
