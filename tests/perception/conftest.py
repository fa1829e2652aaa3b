"""Frames for perception tests: the simulator's layered towels, judged by its truth."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.frame import DepthFrame
from unfold_towel.perception.detect import detect_features
from unfold_towel.perception.features import TowelFeatures
from unfold_towel.tasks.hold import grasp_from_cell

Detect = Callable[[DepthFrame], TowelFeatures]


@pytest.fixture(scope="session")
def detect(config: CellConfig) -> Detect:
    """Perception as a cell runs it: the grasp pixel from the hold pose through the camera."""

    def run(frame: DepthFrame) -> TowelFeatures:
        pixel, point = grasp_from_cell(config, frame.camera_in_base)
        return detect_features(frame, (float(pixel[0]), float(pixel[1])), point)

    return run
