"""The true neighbouring corners as an unfolding step's targets: a benchmark's oracle.

The episode benchmark loses towels at every link of a chain: where the target is
aimed, whether the pinch takes one sheet, how the spread is stretched, and
whether the check believes what it sees. Giving the task the true corners
removes the first link, so what is still lost is the rest's. This reads ground
truth to steer, which nothing on a cell may do; it lives beside the benchmark
that judges by the same ground truth, and only ``bench episodes --targets true``
uses it.
"""

from __future__ import annotations

import numpy as np
from unfold_towel.configs.cell import ArmName
from unfold_towel.robots.sim.backend import SimWorld
from unfold_towel.robots.sim.truth import CORNER_NAMES
from unfold_towel.tasks.records import Candidate
from unfold_towel.tasks.spread import shortest_side

SOURCE = "true corner"
"""How the oracle's candidates' ``source`` begins: the grasp tally counts them apart."""


class TrueCorners:
    """The two corners next to the one the holder pinches, each at its cloth vertex (the
    ground truth's corner position), the one in the camera's view first. Nothing when
    the holder pinches no corner: then no corner neighbours it, and the task goes by its
    own targets.

    The side and its shortest bound are the task's own estimates from the hang, as for
    a corner in view: the oracle says where the corner is, not how big the towel is.
    """

    def __init__(self, world: SimWorld) -> None:
        self.world = world

    def targets(self, holder: ArmName, hang_m: float | None) -> list[Candidate]:
        held = self.world.judge().corners_held[holder]
        if held is None:
            return []
        k = CORNER_NAMES.index(held)
        seen = self.world.corners_seen()
        neighbours = sorted((k ^ 1, k ^ 2), key=lambda j: not seen[j].visible)
        side = shortest = None
        if hang_m is not None:
            side, shortest = hang_m / np.sqrt(2.0), shortest_side(hang_m)
        return [
            Candidate(
                np.array(seen[j].position_in_base),
                0.0,
                side,
                None,
                f"{SOURCE} {CORNER_NAMES[j]} ({'in view' if seen[j].visible else 'hidden'})",
                shortest,
            )
            for j in neighbours
        ]
