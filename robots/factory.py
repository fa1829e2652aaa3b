"""Opening the configured cell: the one place that knows which backends exist."""

from __future__ import annotations

from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.configs.cell import CellConfig
from unfold_towel.errors import ConfigError
from unfold_towel.robots.interface import Cell


def open_cell(config: CellConfig, planner: GraspPlanner, seed: int) -> Cell:
    """The cell of ``config.backend``; a simulated cell starts with the towel in gripper A
    at the hold pose, its arm on the IK branch nearest home, the other arm at home."""
    if config.backend == "sim":
        from unfold_towel.robots.sim.backend import SimWorld, sim_cell

        _, q = planner.holding_configuration()
        return sim_cell(SimWorld(config, planner.cell, q, seed))
    raise ConfigError("backend", f"'{config.backend}' has no driver in this installation")
