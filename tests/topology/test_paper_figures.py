"""The seed paper's worked cases (Figs. 4 to 8), from its descriptions, with hand-supplied
features: what the paper validated by eye, checked here by number."""

from __future__ import annotations

import math

import numpy as np
import pytest
from unfold_towel.topology.analysis import Analysis, analyse

from tests.topology.drawings import HEIGHT_M, WIDTH_M, along, drawing, mirror, rectangle


def labels_by_name(analysis: Analysis, names: list[str]) -> dict[str, str]:
    """Edge labels of the winning configuration, keyed by the drawing's edge names."""
    labels = analysis.edge_labels(analysis.best)
    return {name: labels.get(i, "none") for i, name in enumerate(names)}


def layer_edges(analysis: Analysis, names: list[str]) -> list[set[str]]:
    graph = analysis.graph
    return [
        {names[graph.links[k].edge] for k in layer.links if graph.links[k].edge >= 0}
        for layer in analysis.layers
    ]


def fig4() -> tuple[Analysis, list[str]]:
    """Fig. 4: the towel's upper corner folded over to the front along a line from the
    grasp point: a quadrilateral (e1 to e4) and, on it, a triangle (e4, e5, e6)."""
    p = rectangle()
    p["F"] = along(p["U"], p["L"], 0.5)  # where the fold leaves the right side
    p["U'"] = mirror(p["U"], p["G"], p["F"])
    edges = [
        ("G", "S", "outline"),  # e1
        ("S", "L", "outline"),  # e2
        ("L", "F", "outline"),  # e3
        ("F", "G", "fold"),  # e4: the folding axis
        ("F", "U'", "outline"),  # e5
        ("U'", "G", "outline"),  # e6
    ]
    return analyse(drawing(p, edges, front=("U'",))), ["e1", "e2", "e3", "e4", "e5", "e6"]


def test_fig4_layers_are_a_quadrilateral_and_a_triangle_on_it() -> None:
    analysis, names = fig4()
    assert layer_edges(analysis, names) == [{"e1", "e2", "e3", "e4"}, {"e4", "e5", "e6"}]
    assert [layer.shape for layer in analysis.layers] == ["quadrilateral", "triangle"]
    # The triangle's lower junction is j5 (F), where e4 and e5 meet.
    triangle = analysis.layers[1]
    features = analysis.features
    at_lower = {
        i
        for j in features.junctions
        if j.pixel == tuple(analysis.graph.pixels[triangle.lower])
        for i in j.edges
    }
    assert {names[i] for i in at_lower} == {"e3", "e4", "e5"}


def test_fig4_unfolds_the_triangle_over_its_folding_axis() -> None:
    analysis, names = fig4()
    best = analysis.best
    assert [p.how for p in best.placements] == ["diagonal", "folding_axis"]
    assert labels_by_name(analysis, names) == {
        "e1": "left",
        "e2": "lower",
        "e3": "right",
        "e4": "fold",
        "e5": "right",
        "e6": "upper",
    }
    width, height = best.size_m
    assert width == pytest.approx(WIDTH_M, abs=0.01)
    assert height == pytest.approx(HEIGHT_M, abs=0.01)
    # The triangle goes back where it came from: the upper corner at (width, 0).
    flap = analysis.layer_polygon_m(best, 1)
    assert np.min(np.linalg.norm(flap - [width, 0.0], axis=1)) < 0.01


def test_fig5_the_lowest_layer_covers_the_diagonal_and_the_omega_test_names_the_lower_side() -> (
    None
):
    """Fig. 5: the layer with the lowest point holds the diagonal; whether its edges at that
    point are the lower side or a side is open until the angle test settles it."""
    p = rectangle()
    names = ["upper", "left", "right", "lower"]
    edges = [
        ("G", "U", "outline"),
        ("G", "S", "outline"),
        ("U", "L", "outline"),
        ("S", "L", "outline"),
    ]
    analysis = analyse(drawing(p, edges))
    assert len(analysis.layers) == 1
    diagonal = analysis.layers[analysis.diagonal_layer]
    assert analysis.graph.grasp in diagonal.nodes
    assert analysis.graph.heights_m[diagonal.lower] == min(analysis.graph.heights_m)
    # Both readings of the corner at the lowest point are enumerated...
    assert {c.upper_side for c in analysis.configurations} == {"left", "right"}
    # ... and omega picks the flatter edge at the lowest point (S-L here) as the lower side.
    assert analysis.best.indicators["omega"] > 0.9
    assert labels_by_name(analysis, names) == {n: n for n in names}
    assert not analysis.tied


def test_fig5_a_square_towel_is_a_reported_tie() -> None:
    """The rare square towel: both readings score alike, and the tie is reported."""
    side = 0.5
    d = side / math.sqrt(2.0)
    p = {"G": (0.0, 0.0), "U": (d, d), "S": (-d, d), "L": (0.0, 2 * d)}
    edges = [
        ("G", "U", "outline"),
        ("G", "S", "outline"),
        ("U", "L", "outline"),
        ("S", "L", "outline"),
    ]
    analysis = analyse(drawing(p, edges))
    first, second = analysis.configurations[:2]
    assert first.score == pytest.approx(second.score, abs=1e-6)
    assert analysis.tied


def fig6b() -> tuple[Analysis, list[str]]:
    """Fig. 6.b: two layers folded off the diagonal layer, each through its own folding
    axis: the upper corner over to the front from the grasp point, and the left corner
    flopped over lower down (a layer that starts below the grasp point)."""
    p = rectangle()
    p["F"] = along(p["U"], p["L"], 0.5)
    p["U'"] = mirror(p["U"], p["G"], p["F"])
    p["P"] = along(p["G"], p["S"], 0.7)
    p["Q"] = along(p["S"], p["L"], 0.3)
    p["S'"] = mirror(p["S"], p["P"], p["Q"])
    edges = [
        ("G", "P", "outline"),
        ("P", "Q", "fold"),
        ("Q", "L", "outline"),
        ("L", "F", "outline"),
        ("F", "G", "fold"),
        ("F", "U'", "outline"),
        ("U'", "G", "outline"),
        ("P", "S'", "outline"),
        ("S'", "Q", "outline"),
    ]
    names = ["GP", "PQ", "QL", "LF", "FG", "FU'", "U'G", "PS'", "S'Q"]
    return analyse(drawing(p, edges, front=("U'", "S'"))), names


def test_fig6b_folding_axes_connect_both_flaps_to_the_diagonal_layer() -> None:
    analysis, names = fig6b()
    assert len(analysis.layers) == 3
    best = analysis.best
    placements = {i: (p.how, p.parent) for i, p in enumerate(best.placements)}
    diagonal = analysis.diagonal_layer
    flaps = [i for i in placements if i != diagonal]
    assert all(placements[i] == ("folding_axis", diagonal) for i in flaps)
    assert labels_by_name(analysis, names) == {
        "GP": "left",
        "PQ": "fold",
        "QL": "lower",
        "LF": "right",
        "FG": "fold",
        "FU'": "right",
        "U'G": "upper",
        "PS'": "left",
        "S'Q": "lower",
    }
    # Unfolded, the three layers tile the towel without overlapping.
    polygons = [analysis.layer_polygon_m(best, i) for i in range(3)]
    assert best.cost < 0.01
    assert all(np.all(poly >= -0.01) for poly in polygons)


def test_fig6_a_folding_axis_chain_unfolds_a_flap_folded_twice() -> None:
    """Fig. 6.a: a flap folded over, its tip folded back again: each layer is placed
    against the one it was folded from, through their common edge."""
    p = rectangle()
    p["F"] = along(p["U"], p["L"], 0.5)
    p["U'"] = mirror(p["U"], p["G"], p["F"])
    p["H"] = along(p["F"], p["U'"], 0.5)
    p["U''"] = mirror(p["U'"], p["G"], p["H"])
    edges = [
        ("G", "S", "outline"),
        ("S", "L", "outline"),
        ("L", "F", "outline"),
        ("F", "G", "fold"),
        ("F", "H", "outline"),
        ("H", "G", "fold"),
        ("H", "U''", "outline"),
        ("U''", "G", "outline"),
    ]
    names = ["GS", "SL", "LF", "FG", "FH", "HG", "HU''", "U''G"]
    analysis = analyse(drawing(p, edges, front=("H", "U''")))
    best = analysis.best
    assert len(analysis.layers) == 3
    chain = {p.layer: p.parent for p in best.placements if p.how == "folding_axis"}
    assert len(chain) == 2
    # One flap hangs off the diagonal layer, the other off that flap.
    first = next(layer for layer, parent in chain.items() if parent == analysis.diagonal_layer)
    assert set(chain.values()) == {analysis.diagonal_layer, first}
    labels = labels_by_name(analysis, names)
    assert labels == {
        "GS": "left",
        "SL": "lower",
        "LF": "right",
        "FG": "fold",
        "FH": "right",
        "HG": "fold",
        "HU''": "right",
        "U''G": "upper",
    }


def neighbour_votes(analysis: Analysis) -> set[float]:
    return {c.indicators["neighbourhood"] for c in analysis.configurations}


def hanging_triangle(p: dict[str, tuple[float, float]], along_edge: tuple[str, str]) -> None:
    """Adds X, a layer from the grasp point with no folding axis in view, lying beside
    the edge ``along_edge`` (from G) outside it and as long as it."""
    g, end = (p[n] for n in along_edge)
    p["X1"] = (end[0] - 0.004, end[1] - 0.004)
    p["X2"] = along(p["X1"], mirror(end, g, (end[0] - 0.3, end[1] + 0.05)), 0.4)


def fig7(exception: str) -> Analysis:
    """Fig. 7's configurations, where the neighbourhood indicator must stay silent:
    b) the layer with the diagonal is the neighbour; a) the neighbour is the layer folded
    from it that covers it whole. "none" draws the case where the indicator speaks."""
    p = rectangle()
    edges = [("G", "S", "outline"), ("S", "L", "outline"), ("L", "U", "outline")]
    front: tuple[str, ...] = ("X1", "X2")
    if exception == "diagonal":  # Fig. 7.b: X lies against the diagonal layer's left side
        edges.append(("U", "G", "outline"))
        hanging_triangle(p, ("G", "S"))
    elif exception == "covering":  # Fig. 7.a: a flap over all of it, X lies against the flap
        p["U"] = along(p["G"], p["U"], 0.5)  # the diagonal layer: a narrow quadrilateral
        p["V"] = (p["S"][0] - 0.06, p["S"][1])  # the flap's corners, just outside it
        p["W"] = (p["L"][0] - 0.02, p["L"][1] - 0.005)
        edges += [("U", "G", "fold"), ("G", "V", "outline"), ("V", "W", "outline")]
        edges += [("W", "U", "outline")]
        front += ("V", "W")
        hanging_triangle(p, ("G", "V"))
    else:  # X lies against a flap that leaves the diagonal layer in view
        p["F"] = along(p["U"], p["L"], 0.5)
        p["U'"] = mirror(p["U"], p["G"], p["F"])
        edges = [*edges[:2], ("L", "F", "outline"), ("F", "G", "fold")]
        edges += [("F", "U'", "outline"), ("U'", "G", "outline")]
        front += ("U'",)
        p["X1"] = (p["U'"][0] - 0.004, p["U'"][1] - 0.004)
        p["X2"] = (p["U'"][0] - 0.12, p["U'"][1] - 0.18)
    edges += [("G", "X1", "outline"), ("X1", "X2", "outline"), ("X2", "G", "outline")]
    return analyse(drawing(p, edges, front=front))


def test_fig7b_no_indicator_when_the_neighbour_is_the_diagonal_layer() -> None:
    analysis = fig7("diagonal")
    assert len(analysis.layers) == 2
    assert any(p.how in ("as_hung", "mirrored", "attached") for p in analysis.best.placements)
    assert neighbour_votes(analysis) == {0.0}


def test_fig7a_no_indicator_when_the_neighbour_covers_the_diagonal_layer() -> None:
    analysis = fig7("covering")
    hows = [p.how for p in analysis.best.placements]
    assert hows.count("folding_axis") == 1
    assert neighbour_votes(analysis) == {0.0}


def test_fig7_otherwise_the_indicator_sets_a_layer_against_its_neighbour() -> None:
    analysis = fig7("none")
    assert neighbour_votes(analysis) != {0.0}
    best = analysis.best
    assert best.indicators["neighbourhood"] == 1.0
    flap = next(p.layer for p in best.placements if p.how == "folding_axis")
    # X is set against the flap by the indicator, not folded off it: no axis joins them.
    assert all(p.parent != flap for p in best.placements if p.how == "folding_axis")


def fig8() -> tuple[Analysis, list[str]]:
    """Fig. 8: five layers. L1, L2 and L3 hang together through folding axes (the right
    corner region folded over to the front, its tip folded back); L4 and L5 through theirs
    (L5 folded onto L4), but nothing in view joins L4 to the first three: it lies by L3
    and holds e3, the shortest edge at the grasp point, along the towel's upper side."""
    p = rectangle()
    p["F"] = along(p["U"], p["L"], 0.3)
    p["U'"] = mirror(p["U"], p["G"], p["F"])
    p["H"] = along(p["F"], p["U'"], 0.5)
    p["U''"] = mirror(p["U'"], p["G"], p["H"])
    a = along(p["G"], p["U"], 0.6)  # L4's corner, on the upper side...
    b = along(p["U''"], a, 0.4)
    p["P"], p["Q"] = along(p["G"], a, 0.4), along(a, b, 0.4)
    p["A'"] = mirror(a, p["P"], p["Q"])  # ... folded over P-Q onto L4: L5
    p["B"] = b
    edges = [
        ("S", "L", "outline"),  # e1, at the lowest point
        ("G", "S", "outline"),  # e2
        ("L", "F", "outline"),  # e4
        ("F", "G", "fold"),
        ("F", "H", "outline"),
        ("H", "G", "fold"),
        ("H", "U''", "outline"),
        ("U''", "G", "outline"),
        ("G", "P", "outline"),  # e3, L4
        ("P", "Q", "fold"),
        ("Q", "B", "outline"),
        ("B", "G", "outline"),
        ("P", "A'", "outline"),  # L5
        ("A'", "Q", "outline"),
    ]
    names = ["e1", "e2", "e4", "FG", "FH", "HG", "HU''", "U''G", "e3", "PQ", "QB", "BG"]
    names += ["PA'", "A'Q"]
    front = ("H", "U''", "P", "Q", "B", "A'")
    return analyse(drawing(p, edges, front=front)), names


def test_fig8_five_layers_two_groups_and_the_final_indicators_choose() -> None:
    analysis, names = fig8()
    assert sorted(map(sorted, layer_edges(analysis, names))) == sorted(
        map(
            sorted,
            [
                {"e1", "e2", "e4", "FG"},  # L1, the diagonal layer
                {"FG", "FH", "HG"},  # L2
                {"HG", "HU''", "U''G"},  # L3
                {"e3", "PQ", "QB", "BG"},  # L4
                {"PQ", "PA'", "A'Q"},  # L5
            ],
        )
    )
    best = analysis.best
    assert [p.how for p in best.placements].count("folding_axis") == 3  # L2, L3; L5 on L4
    choice = next(p for p in best.placements if p.how in ("as_hung", "mirrored", "attached"))
    # Fig. 8.c: e3 (shortest at the grasp point) and e1 (shortest at the lowest point)
    # incline alike and are named upper and lower; omega agrees that e1 is the lower side.
    labels = labels_by_name(analysis, names)
    assert (labels["e1"], labels["e2"], labels["e4"], labels["e3"]) == (
        "lower",
        "left",
        "right",
        "upper",
    )
    assert best.indicators["inclination"] == 1.0
    assert best.indicators["omega"] > 0.9
    # Fig. 8.b: L4 (and L5 with it) placed otherwise is evaluated too, and does not win.
    others = [
        c
        for c in analysis.configurations
        if not np.allclose(c.placements[choice.layer].to_towel, choice.to_towel, atol=1e-3)
    ]
    assert others
    assert all(c.score <= best.score for c in others)
