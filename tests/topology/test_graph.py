"""The feature graph on layered frames with the generator's true features."""

from __future__ import annotations

import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.tasks.topology_bench import configuration_correct
from unfold_towel.topology.graph import HIDDEN

from tests.topology.layered import analysed_from_truth


@pytest.mark.parametrize("seed", [4445, 4502])
def test_a_side_ending_against_a_flaps_border_runs_on_behind_it_to_the_grasp(
    config: CellConfig, seed: int
) -> None:
    """A flap folded over the front at the held corner hides the top of a side of the layer
    behind: the side ends against the flap's border (a T-junction, the paper's Fig. 3.b),
    in line with the grasp point. It goes on, hidden, up to the fingers, so the layer
    behind closes round the flap and shares its fold; cut off at the flap's border, the
    layers met along that border only and the flap was taken to run on across it."""
    simulated = layered_frame(config, seed)
    analysis = analysed_from_truth(config, simulated)
    graph = analysis.graph
    diagonal = analysis.layers[analysis.diagonal_layer]
    hidden = [graph.links[k] for k in diagonal.links if graph.links[k].edge == HIDDEN]
    assert any(graph.grasp in (link.upper, link.lower) for link in hidden)
    assert configuration_correct(analysis, simulated.truth)
