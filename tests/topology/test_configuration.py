"""Edge labels where the geometry cannot check perception's call; the search's two
timing cases, searched as they should be."""

from __future__ import annotations

import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.perception.features import EdgeKind
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.tasks.drawn_features import fan_features, flapped_features
from unfold_towel.tasks.topology_bench import configuration_correct
from unfold_towel.topology.analysis import analyse
from unfold_towel.topology.configuration import CHOICES, KEEP, SIDES
from unfold_towel.topology.graph import HIDDEN

from tests.topology.drawings import along, drawing, rectangle
from tests.topology.layered import analysed_from_truth


def test_a_lone_layer_keeps_the_fold_perception_saw_on_its_outline() -> None:
    """A strip along the right side folded behind: the one visible layer's right edge is
    where the towel turns back. Its rectangle is fitted to that layer alone, so every
    edge lies on a side of it and only the fold call tells that edge from the side."""
    p = rectangle()
    p["A"] = along(p["G"], p["U"], 0.7)
    p["B"] = along(p["S"], p["L"], 0.7)
    edges = [
        ("G", "A", "outline"),
        ("A", "B", "fold"),
        ("B", "S", "outline"),
        ("S", "G", "outline"),
    ]
    analysis = analyse(drawing(p, edges))
    assert len(analysis.layers) == 1
    labels = analysis.edge_labels(analysis.best)
    assert labels[1] == "fold"
    assert all(labels[i] != "fold" for i in (0, 2, 3))


def test_twelve_layers_placed_by_their_folding_axes_are_searched_to_the_end() -> None:
    """The timing case of a much folded towel: every flap has one placement the rules
    allow, over its fold, so the search is complete and the winner folds every flap."""
    analysis = analyse(flapped_features(12))
    assert len(analysis.layers) == 12
    assert analysis.search_complete
    hows = [p.how for i, p in enumerate(analysis.best.placements) if i != analysis.diagonal_layer]
    assert hows == ["folding_axis"] * 11


def test_twelve_layers_open_to_choice_stop_at_the_bound_and_say_so() -> None:
    """The worst case: no folding axis places any layer, 2^11 readings. The search stops
    at its bound, says so, and still reports whole configurations, best first."""
    analysis = analyse(fan_features(12))
    assert len(analysis.layers) == 12
    assert not analysis.search_complete
    assert 1 <= len(analysis.configurations) <= KEEP
    scores = [c.score for c in analysis.configurations]
    assert scores == sorted(scores, reverse=True)
    for configuration in analysis.configurations:
        hows = {
            p.how for i, p in enumerate(configuration.placements) if i != analysis.diagonal_layer
        }
        assert hows <= set(CHOICES)


@pytest.mark.parametrize("seed", [739, 2028])
def test_a_side_passing_behind_a_flaps_corner_bounds_its_layer_behind_it(
    config: CellConfig, seed: int
) -> None:
    """Layered frames with true features: a flap folded over the front pokes its corner
    out past a side of the layer beneath, so that side is seen in two pieces, each ending
    against the flap's borders. The layer beneath closes across the gap, behind the flap;
    round the flap's corner, it used that corner up and the flap closed no layer."""
    simulated = layered_frame(config, seed)
    analysis = analysed_from_truth(config, simulated)
    behind = set(analysis.graph.behind)
    assert behind & set(analysis.layers[analysis.diagonal_layer].links)
    assert len(analysis.layers) == len(simulated.truth.layers) == 2
    assert configuration_correct(analysis, simulated.truth)


@pytest.mark.parametrize("seed", [2264, 2681])
def test_a_flaps_border_a_little_off_a_side_is_still_that_side(
    config: CellConfig, seed: int
) -> None:
    """Layered frames with the generator's true features. A border seen inside the
    silhouette, with a step, is a flap's free edge: a side of the towel. Folded back over
    its folding axis, the flap's border lands 4 to 9 cm off that side here, beyond the 5%
    of the diagonal allowed an edge on the outline; a border may lie twice as far."""
    simulated = layered_frame(config, seed)
    analysis = analysed_from_truth(config, simulated)
    assert configuration_correct(analysis, simulated.truth)


@pytest.mark.parametrize("seed", [2737, 2798, 4664, 4676])
def test_a_flap_folded_behind_showing_past_a_side_is_folded_over_the_fold(
    config: CellConfig, seed: int
) -> None:
    """Layered frames with true features: a flap folded behind pokes out past a side of
    the layer in front, so the two layers meet along that side, an outline. An outline is
    no folding axis: the flap is joined to the front layer at the front layer's fold, and
    is placed folded over that; folded over the side, its border came out as the side."""
    simulated = layered_frame(config, seed)
    analysis = analysed_from_truth(config, simulated)
    assert len(analysis.layers) == 2
    assert configuration_correct(analysis, simulated.truth)


@pytest.mark.parametrize("seed", [2917, 4911])
def test_layers_sharing_a_fold_and_an_outline_fold_over_the_fold(
    config: CellConfig, seed: int
) -> None:
    """Two layers sharing a fold and an outline are folded over the fold: the outline is
    the towel's border, no axis, and the placements it offered won here."""
    simulated = layered_frame(config, seed)
    analysis = analysed_from_truth(config, simulated)
    assert configuration_correct(analysis, simulated.truth)


@pytest.mark.parametrize("seed", [2327, 4198, 4282, 4398])
def test_a_flaps_border_over_a_layer_behind_it_is_a_side(config: CellConfig, seed: int) -> None:
    """A flap's border crossing a layer behind bounds both in the image, and the layer
    behind, placed first, puts it mid-towel, where its own sheet runs on under the flap.
    An outline is the towel's border, so it takes the side the flap puts it on."""
    simulated = layered_frame(config, seed)
    analysis = analysed_from_truth(config, simulated)
    graph, best = analysis.graph, analysis.best
    shared = [
        k
        for k, link in enumerate(graph.links)
        if link.edge != HIDDEN
        and analysis.features.edges[link.edge].kind is EdgeKind.OUTLINE
        and sum(k in layer.links for layer in analysis.layers) > 1
    ]
    assert shared
    assert all(best.link_labels[k] in SIDES for k in shared)
    assert configuration_correct(analysis, simulated.truth)


@pytest.mark.parametrize("seed", [4165, 4925])
def test_a_strip_too_thin_for_a_layer_has_its_border_on_the_side_by_its_fold(
    config: CellConfig, seed: int
) -> None:
    """A strip a few pixels wide folded along a side: its fold and its free border join the
    same two junctions, and no layer closes between them. The border, an outline, lies
    on the side the fold lies by; left unlabelled, the fold beside it stood for it."""
    simulated = layered_frame(config, seed)
    analysis = analysed_from_truth(config, simulated)
    graph, best = analysis.graph, analysis.best
    in_layers = {k for layer in analysis.layers for k in layer.links}
    doubled = [
        k
        for k, link in enumerate(graph.links)
        if k not in in_layers
        and link.edge != HIDDEN
        and analysis.features.edges[link.edge].kind is EdgeKind.OUTLINE
        and any(
            other == link.lower
            and analysis.features.edges[graph.links[j].edge].kind is EdgeKind.FOLD
            for j, other in graph.neighbours(link.upper)
            if graph.links[j].edge != HIDDEN
        )
    ]
    assert doubled
    assert all(best.link_labels[k] in SIDES for k in doubled)
    assert configuration_correct(analysis, simulated.truth)
