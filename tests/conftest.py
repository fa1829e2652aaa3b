"""Shared fixtures: the default cell is loaded once per session, it takes ~0.3 s."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import ArmName, CellConfig, load_cell
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import JointConfiguration
from unfold_towel.perception.detect import detect_features
from unfold_towel.perception.features import TowelFeatures
from unfold_towel.tasks.hold import grasp_from_cell

REPO = Path(__file__).resolve().parents[1]
ROBOT_YAML = REPO / "configs" / "robot.yaml"
BAXTER_YAML = REPO / "configs" / "baxter.yaml"


@pytest.fixture(scope="session")
def config() -> CellConfig:
    return load_cell(ROBOT_YAML)


@pytest.fixture(scope="session")
def cell(config: CellConfig) -> CellModel:
    return CellModel.from_config(config)


@pytest.fixture(scope="session")
def planner(cell: CellModel) -> GraspPlanner:
    return GraspPlanner(cell)


@pytest.fixture(scope="session")
def q_hold(planner: GraspPlanner) -> JointConfiguration:
    """Left gripper at the hold pose, right arm at home."""
    return planner.holding_configuration()[1]


Detect = Callable[[DepthFrame], TowelFeatures]


@pytest.fixture(scope="session")
def detect(config: CellConfig) -> Detect:
    """Perception as a cell runs it: the grasp pixel from the hold pose through the camera."""

    def run(frame: DepthFrame) -> TowelFeatures:
        pixel, point = grasp_from_cell(config, frame.camera_in_base)
        return detect_features(frame, (float(pixel[0]), float(pixel[1])), point)

    return run


def with_one_layer_gaps(config: CellConfig, gaps: dict[ArmName, float]) -> CellConfig:
    """``config`` with these grippers' ``one_layer_gap_m``: a scenario kept on the path it
    was written on, whatever the grippers read."""
    for name, gap in gaps.items():
        gripper = config.arms[name].gripper.model_copy(update={"one_layer_gap_m": gap})
        arm = config.arms[name].model_copy(update={"gripper": gripper})
        config = config.model_copy(update={"arms": {**config.arms, name: arm}})
    return config
