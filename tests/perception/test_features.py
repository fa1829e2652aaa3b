"""Feature values: their JSON form and the paper's classes."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.perception.assembly import classify
from unfold_towel.perception.debug_image import draw_features
from unfold_towel.perception.features import EdgeClass, TowelFeatures
from unfold_towel.robots.sim.layered import layered_frame

from tests.conftest import Detect


def test_json_round_trip(config: CellConfig, detect: Detect) -> None:
    features = detect(layered_frame(config, 8).frame)
    again = TowelFeatures.from_dict(features.to_dict())
    assert again.to_dict() == features.to_dict()
    assert [e.edge_class for e in again.edges] == [e.edge_class for e in features.edges]


@pytest.mark.parametrize(
    ("direction", "expected"),
    [
        ((0.0, 1.0), EdgeClass.VERTICAL),
        ((0.3, 1.0), EdgeClass.VERTICAL),  # 17 degrees, within the default 20
        ((-1.0, 1.0), EdgeClass.LEFT),
        ((1.0, 1.0), EdgeClass.RIGHT),
        ((1.0, 0.1), EdgeClass.HORIZONTAL),
        ((-1.0, -0.1), EdgeClass.HORIZONTAL),
    ],
)
def test_classes_follow_gravity_in_the_image(
    direction: tuple[float, float], expected: EdgeClass
) -> None:
    d = np.array(direction) / np.linalg.norm(direction)
    assert classify(d, np.array([0.0, 1.0]), 20.0) is expected
    # A camera rolled by 90 degrees sees gravity along +u: the classes turn with it.
    rolled = np.array([d[1], -d[0]])
    assert classify(rolled, np.array([1.0, 0.0]), 20.0) is expected


def test_class_tolerance_is_configurable() -> None:
    d = np.array([0.3, 1.0]) / np.hypot(0.3, 1.0)
    assert classify(d, np.array([0.0, 1.0]), 10.0) is EdgeClass.RIGHT


def test_debug_picture_marks_edges_junctions_and_grasp(config: CellConfig, detect: Detect) -> None:
    frame = layered_frame(config, 8).frame
    picture = draw_features(frame.depth_m, detect(frame))
    assert picture.shape == (960, 1280, 3)
    assert picture.dtype == np.uint8
    coloured = np.ptp(picture.reshape(-1, 3).astype(int), axis=1) > 100
    assert coloured.sum() > 1000
