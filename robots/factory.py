"""Opening the configured cell: the one place that knows which backends exist."""

from __future__ import annotations

from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.configs.cell import CellConfig
from unfold_towel.errors import ConfigError
from unfold_towel.robots.interface import Cell


def open_cell(config: CellConfig, planner: GraspPlanner, seed: int) -> Cell:
    """The cell of ``config.backend``."""
    if config.backend == "sim":
        return open_sim_cell(config, planner, seed)
    if config.backend == "real":
        from unfold_towel.robots.real import open_real_cell

        return open_real_cell(config, planner.cell)
    raise ConfigError("backend", f"'{config.backend}' has no driver in this installation")


def open_sim_cell(config: CellConfig, planner: GraspPlanner, seed: int) -> Cell:
    """The simulated twin of the configured cell, whatever its backend: the towel in
    gripper A at the hold pose, its arm on the IK branch nearest home, the other arm at
    home."""
    from unfold_towel.robots.sim.backend import SimWorld, sim_cell

    _, q = planner.holding_configuration()
    return sim_cell(SimWorld(config, planner.cell, q, seed))
