"""Shared fixtures: the default cell is loaded once per session, it takes ~0.3 s."""

from __future__ import annotations

from pathlib import Path

import pytest
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import CellConfig, load_cell
from unfold_towel.geometry import JointConfiguration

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
