"""The oracle gives the true corners next to the held one, and only while one is held."""

from __future__ import annotations

import numpy as np
from unfold_towel.configs.cell import ArmName, CellConfig, SimConfig, TaskConfig
from unfold_towel.robots.sim.backend import SimWorld
from unfold_towel.robots.sim.truth import CORNER_NAMES
from unfold_towel.tasks.episode_bench import planner_for
from unfold_towel.tasks.true_targets import TrueCorners

WIDTH, HEIGHT = 0.5, 0.4


def _small(config: CellConfig) -> CellConfig:
    return config.model_copy(
        update={
            "sim": SimConfig(towel_size_m=(WIDTH, HEIGHT), towel_spacing_m=0.05, style="clean"),
            "task": TaskConfig(settle_s=1.0, max_regrasps=1),
        }
    )


def test_the_neighbouring_corners_in_view_first_at_their_vertices(config: CellConfig) -> None:
    small = _small(config)
    planner = planner_for(small)
    _, q = planner.holding_configuration()
    world = SimWorld(small, planner.cell, q, 3)
    source = TrueCorners(world)
    holder = small.hold.arm
    free: ArmName = "right" if holder == "left" else "left"
    given = source.targets(holder, hang_m=0.64)
    assert len(given) == 2
    seen = world.corners_seen()
    held_name = world.judge().corners_held[holder]
    assert held_name is not None
    held = CORNER_NAMES.index(held_name)
    corners = {held ^ 1, held ^ 2}
    reached = set()
    for candidate in given:
        vertex = world.nearest_vertex(candidate.point_in_base)
        # At the corner's own vertex: nothing on the towel nearer a neighbour.
        assert world.from_neighbours_m(held_name, [vertex]) == 0.0
        ab = world.towel_ab[vertex]
        reached |= {j for j in corners if np.allclose(ab, seen[j].towel_ab)}
        assert not candidate.handover
        # The side and its bound are the task's own estimates from the hang.
        assert candidate.side_length_m is not None
        assert abs(candidate.side_length_m - 0.64 / np.sqrt(2.0)) < 1e-9
    assert reached == corners
    visible = [seen[j].visible for j in sorted(corners, key=lambda j: not seen[j].visible)]
    assert [("in view" in c.source) for c in given] == visible
    # No corner pinched, none neighbours it: the task goes by its own targets.
    assert source.targets(free, hang_m=None) == []
