"""Layer extraction on layered frames with the generator's true features."""

from __future__ import annotations

import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.tasks.topology_bench import configuration_correct

from tests.topology.layered import analysed_from_truth


@pytest.mark.parametrize("seed", [2150, 2293, 4639])
def test_a_strip_folded_over_a_side_is_a_layer_when_the_side_opposite_is_a_fold_too(
    config: CellConfig, seed: int
) -> None:
    """A strip folded over along one side shares the lower corner of the layer beneath
    and is left one edge of its own, its free border, running across that layer. Here
    the layer's far side is a fold as well (a strip folded behind), so both pieces the
    border cuts the layer into hold a fold; the strip is the one holding the corner."""
    simulated = layered_frame(config, seed)
    analysis = analysed_from_truth(config, simulated)
    lower = analysis.layers[analysis.diagonal_layer].lower
    strips = [
        layer
        for i, layer in enumerate(analysis.layers)
        if i != analysis.diagonal_layer and layer.lower == lower
    ]
    assert strips
    assert configuration_correct(analysis, simulated.truth)


@pytest.mark.parametrize("seed", [2048, 2520, 4745])
def test_a_flaps_border_along_the_side_behind_it_stays_the_flaps(
    config: CellConfig, seed: int
) -> None:
    """A flap folded over the front at the held corner lays its border along the side of
    the layer behind, from the grasp point down: two edges join the same two junctions,
    the side and the border. The layer behind, closed first, takes one; the flap takes
    the other, not the side again, or the border is labelled as that side."""
    simulated = layered_frame(config, seed)
    analysis = analysed_from_truth(config, simulated)
    used: dict[frozenset[int], set[int]] = {}
    for layer in analysis.layers:
        for k in layer.links:
            link = analysis.graph.links[k]
            used.setdefault(frozenset((link.upper, link.lower)), set()).add(link.edge)
    assert any(len(edges) == 2 for edges in used.values()), "one edge serves both layers"
    assert configuration_correct(analysis, simulated.truth)
