"""Bad depth input is refused with a one-line PerceptionError that says what is wrong."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.errors import PerceptionError
from unfold_towel.frame import DepthFrame
from unfold_towel.perception.detect import detect_features
from unfold_towel.perception.params import PerceptionParams
from unfold_towel.perception.segmentation import segment_towel
from unfold_towel.robots.sim.depth_camera import capture
from unfold_towel.robots.sim.layered import layered_frame, static_view
from unfold_towel.tasks.hold import grasp_from_cell

from tests.frames import saved_frame


@pytest.fixture(scope="module")
def grasp(config: CellConfig) -> tuple[float, float]:
    pixel, _ = grasp_from_cell(config, config.camera.pose_in_base.matrix)
    return (float(pixel[0]), float(pixel[1]))


def _with_depth(frame: DepthFrame, depth: np.ndarray) -> DepthFrame:
    return dataclasses.replace(frame, depth_m=depth)


@pytest.fixture(scope="module")
def frame(config: CellConfig) -> DepthFrame:
    return layered_frame(config, 3).frame


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: np.zeros_like(d), "depth image is empty"),
        (lambda d: np.where(d > 2.0, np.nan, d).astype(np.float32), "NaN"),
        (lambda d: d.astype(np.float64), "must be float32"),
        (lambda d: -d, "negative"),
    ],
    ids=["all-zero", "nan", "float64", "negative"],
)
def test_bad_depth_is_named(
    frame: DepthFrame,
    grasp: tuple[float, float],
    make: Callable[[np.ndarray], np.ndarray],
    message: str,
) -> None:
    with pytest.raises(PerceptionError, match=message):
        detect_features(_with_depth(frame, make(frame.depth_m)), grasp)


def test_a_frame_whose_shape_does_not_match_its_camera_cannot_exist(frame: DepthFrame) -> None:
    with pytest.raises(PerceptionError, match="320x240 pixels but the intrinsics describe 640x480"):
        _with_depth(frame, frame.depth_m[::2, ::2].copy())


@pytest.mark.parametrize("grasp", [(-1.0, 100.0), (320.0, 480.0), (float("nan"), 10.0)])
def test_grasp_pixel_outside_the_image(frame: DepthFrame, grasp: tuple[float, float]) -> None:
    with pytest.raises(PerceptionError, match="grasp pixel"):
        detect_features(frame, grasp)


def test_no_towel_in_view(config: CellConfig, grasp: tuple[float, float]) -> None:
    """The room and the closed gripper, as the sensor sees them, with nothing held."""
    empty = capture(static_view(config), config.camera, np.random.default_rng(0), 0.0)
    with pytest.raises(PerceptionError, match="no towel in view"):
        detect_features(empty, grasp)


def test_a_towel_hanging_beside_the_fingertips_is_found(config: CellConfig) -> None:
    """A simulated frame (episode seed 1003, after a handover): the right gripper presents
    the towel tilted with the cloth bunched round its fingers, so that nothing lies
    straight below the fingertips; the towel hangs a few centimetres beside them. The
    grasp pixel and point are the TCP's through forward kinematics, as the task gives
    them. Depth was saved in millimetres."""
    frame = _saved_frame(config, "tilted_hold_depth_mm.png")
    grasp, point = (282.67, 92.38), np.array([-0.1001, -0.3999, 1.5501])
    towel = segment_towel(frame, grasp, point, PerceptionParams()).mask
    rows, cols = np.nonzero(towel)
    assert towel.sum() > 3000
    assert rows.min() < grasp[1] + 20
    assert cols.mean() < grasp[0]
    assert detect_features(frame, grasp, point).edges


def test_a_towel_seen_edge_on_is_found_whole(config: CellConfig) -> None:
    """A simulated frame (`unfold-towel --config configs/robot.yaml --seed 2009 --report
    DIR`, step 1): a small towel hangs edge-on to the camera, about 35 pixels wide, and
    sampled at every fourth pixel it falls apart at its depth steps into crumbs; the
    crumb below the fingertips alone (221 pixels) was taken for the towel and the run
    aborted as 'no towel in view'."""
    frame = _saved_frame(config, "edge_on_hold_depth_mm.png")
    grasp, point = (319.51, 92.34), np.array([0.0, -0.39997, 1.55002])
    towel = segment_towel(frame, grasp, point, PerceptionParams()).mask
    rows, _ = np.nonzero(towel)
    assert towel.sum() > 3000
    assert rows.max() > 250  # down to the towel's lowest point, not the crumb at its top
    assert detect_features(frame, grasp, point).edges


def _saved_frame(config: CellConfig, name: str) -> DepthFrame:
    return saved_frame(config, Path(__file__).parent / "data" / name)
