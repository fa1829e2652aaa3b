"""The simulated camera: exact rendering, and a noise model that matches its parameters."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.configs.cell import DepthSensorConfig
from unfold_towel.geometry import CameraIntrinsics
from unfold_towel.robots.sim.raster import rasterize
from unfold_towel.robots.sim.sensor_noise import apply_sensor_model, projector_shadow

K = CameraIntrinsics(640, 480, 570.3, 570.3, 319.5, 239.5)


def _quad(x0: float, x1: float, y0: float, y1: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    points = np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]])
    return points, np.array([[0, 1, 2], [0, 2, 3]])


def test_rasterised_depth_is_exact_and_deprojects_onto_the_surface() -> None:
    # A tilted plane z = 1.5 + 0.2 x: every seen pixel must deproject onto it.
    points = np.array([[-0.4, -0.3, 1.42], [0.4, -0.3, 1.58], [0.4, 0.3, 1.58], [-0.4, 0.3, 1.42]])
    raster = rasterize(points, np.array([[0, 1, 2], [0, 2, 3]]), K)
    v, u = np.nonzero(raster.hit)
    assert len(u) > 50_000
    xyz = K.deproject(np.stack([u, v], 1), raster.depth_m[v, u])
    np.testing.assert_allclose(xyz[:, 2], 1.5 + 0.2 * xyz[:, 0], atol=1e-9)
    # Perspective-correct attributes: interpolating x itself gives x.
    x_attr = raster.interpolate(np.array([[0, 1, 2], [0, 2, 3]]), points[:, :1])[v, u, 0]
    np.testing.assert_allclose(x_attr, xyz[:, 0], atol=1e-9)


def test_nearer_triangle_wins() -> None:
    far, far_faces = _quad(-3, 3, -3, 3, 2.0)
    near, near_faces = _quad(-0.1, 0.1, -0.1, 0.1, 1.0)
    raster = rasterize(np.concatenate([far, near]), np.concatenate([far_faces, near_faces + 4]), K)
    assert raster.depth_m[240, 320] == pytest.approx(1.0)
    assert raster.face[240, 320] >= 2
    assert raster.depth_m[10, 10] == pytest.approx(2.0)


def _plane_depth(z: float) -> np.ndarray:
    return np.full((480, 640), z)


@pytest.mark.parametrize("z", [1.0, 2.0])
def test_disparity_noise_and_quantisation_match_the_parameters(z: float) -> None:
    sensor = DepthSensorConfig()
    rng = np.random.default_rng(1)
    measured = apply_sensor_model(_plane_depth(z), np.ones((480, 640)), K, sensor, rng)
    valid = measured > 0
    assert valid.mean() > 0.99
    fb = K.fx_in_pixels * sensor.baseline_m
    disparity = fb / measured[valid].astype(np.float64)
    steps = disparity * sensor.subpixel_steps
    # Whole disparity steps, up to the millimetre rounding of the delivered depth.
    half_mm_in_steps = fb / z**2 * 0.0005 * sensor.subpixel_steps
    np.testing.assert_allclose(steps, np.round(steps), atol=1.05 * half_mm_in_steps)
    np.testing.assert_array_equal(np.round(measured * 1000) / 1000, measured)
    error = disparity - fb / z
    step = 1 / sensor.subpixel_steps
    expected = np.sqrt(sensor.disparity_noise_px**2 + step**2 / 12)
    # Unbiased but for the millimetre rounding, which maps each disparity step to one value.
    assert abs(error.mean()) < 0.01 + fb / z**2 * 0.0005
    assert error.std() == pytest.approx(expected, rel=0.1)


def test_axial_noise_grows_with_distance_squared() -> None:
    sensor = DepthSensorConfig()
    spread = []
    for z in (1.0, 2.0):
        measured = apply_sensor_model(
            _plane_depth(z), np.ones((480, 640)), K, sensor, np.random.default_rng(2)
        )
        spread.append(float(measured[measured > 0].std()))
    assert spread[1] / spread[0] == pytest.approx(4.0, rel=0.2)
    # Khoshelham and Elberink: 1.425e-3 z^2 m of noise, here with quantisation on top.
    assert spread[0] == pytest.approx(1.425e-3, rel=0.35)


def test_projector_shadow_falls_beside_the_foreground_away_from_the_projector() -> None:
    depth = _plane_depth(2.0)
    depth[200:280, 300:340] = 1.0
    shadow = projector_shadow(depth, K, 0.075)
    width = K.fx_in_pixels * 0.075 * (1 / 1.0 - 1 / 2.0)  # 21.4 px
    row = shadow[240]
    assert not row[340:].any()
    assert not row[300:340].any()
    assert row[300 - int(width) + 1 : 300].all()
    assert not row[: 300 - int(width) - 1].any()


def test_grazing_and_out_of_range_pixels_are_invalid() -> None:
    sensor = DepthSensorConfig()
    grazing = np.full((480, 640), np.cos(np.radians(80.0)))
    measured = apply_sensor_model(_plane_depth(1.5), grazing, K, sensor, np.random.default_rng(0))
    assert not (measured > 0).any()
    far = apply_sensor_model(
        _plane_depth(5.0), np.ones((480, 640)), K, sensor, np.random.default_rng(0)
    )
    assert not (far > 0).any()


def test_discontinuities_lose_pixels_or_return_them_between_both_sides() -> None:
    sensor = DepthSensorConfig(edge_dropout_probability=0.5, edge_flying_probability=0.5)
    depth = _plane_depth(2.0)
    depth[:, 320:] = 1.5
    measured = apply_sensor_model(depth, np.ones((480, 640)), K, sensor, np.random.default_rng(3))
    edge = measured[:, 320]  # the near side; the far side is also in the projector's shadow
    assert 0.4 < (edge == 0).mean() < 0.6
    between = (edge > 1.56) & (edge < 1.94)
    assert 0.15 < between.mean() < 0.5
