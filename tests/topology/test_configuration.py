"""Edge labels where the configuration's geometry cannot check perception's call."""

from __future__ import annotations

from unfold_towel.topology.analysis import analyse

from tests.topology.drawings import along, drawing, rectangle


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
