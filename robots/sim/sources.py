"""The two simulated frame sources behind one name, as the command line offers them."""

from __future__ import annotations

from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.robots.sim.physics_source import physics_frame
from unfold_towel.robots.sim.truth import SimulatedFrame

SOURCES = ("physics", "layered")


def simulated_frame(cell: CellConfig, source: str, seed: int) -> SimulatedFrame:
    """Frame ``seed`` of ``source``; the same seed always gives the same frame."""
    if source == "physics":
        return physics_frame(cell, seed)
    if source == "layered":
        return layered_frame(cell, seed)
    raise ValueError(f"unknown frame source '{source}'; expected one of {', '.join(SOURCES)}")
