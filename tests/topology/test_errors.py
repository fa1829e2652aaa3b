"""Features that are not a hanging towel: one clear TopologyError each."""

from __future__ import annotations

from dataclasses import replace

import pytest
from unfold_towel.errors import TopologyError
from unfold_towel.perception.features import Junction
from unfold_towel.tasks.drawn_features import drawn_features
from unfold_towel.topology.analysis import analyse

from tests.topology.drawings import drawing, rectangle

EDGES = [
    ("G", "U", "outline"),
    ("G", "S", "outline"),
    ("U", "L", "outline"),
    ("S", "L", "outline"),
]


def test_no_edges() -> None:
    features = replace(drawing(rectangle(), EDGES), edges=(), junctions=())
    with pytest.raises(TopologyError, match="no edges"):
        analyse(features)


def test_edges_that_close_no_layer() -> None:
    p = rectangle()
    with pytest.raises(TopologyError, match="form no layer"):
        analyse(drawing(p, EDGES[:3]))


def test_grasp_pixel_off_the_towel() -> None:
    features = drawing(rectangle(), EDGES)
    away = replace(
        features,
        grasp_pixel=(600.0, 400.0),
        edges=tuple(replace(e, reaches_grasp=False) for e in features.edges),
    )
    with pytest.raises(TopologyError, match="no edge runs up to the grasp pixel"):
        analyse(away)
    with pytest.raises(TopologyError, match="outside the 640x480 image"):
        analyse(replace(features, grasp_pixel=(700.0, 50.0)))


def test_junction_naming_a_missing_edge() -> None:
    features = drawing(rectangle(), EDGES)
    bad = Junction(features.junctions[0].pixel, features.junctions[0].point_camera_m, (0, 9))
    with pytest.raises(TopologyError, match="names edge 9, but there are only 4 edges"):
        analyse(replace(features, junctions=(bad, *features.junctions[1:])))


def test_junction_far_from_an_edge_it_names() -> None:
    features = drawing(rectangle(), EDGES)
    first = features.junctions[0]
    moved = replace(first, pixel=(first.pixel[0] + 40.0, first.pixel[1]))
    with pytest.raises(TopologyError, match="which passes 40 px away"):
        analyse(replace(features, junctions=(moved, *features.junctions[1:])))


def test_towel_running_out_of_the_image() -> None:
    p = rectangle()
    p["L"] = (0.0, 1.3)  # below the bottom of the picture
    with pytest.raises(TopologyError, match="runs out of the image"):
        analyse(drawing(p, EDGES))


def test_a_tangle_of_edges_fails_fast() -> None:
    """A ladder of crossing edges has ways up from its lowest corner that double with
    every rung (a crumpled towel's frame gave over 200 000): refused, not enumerated."""
    points = {"G": (320.0, 60.0), "L": (320.0, 440.0)}
    edges = []
    rungs = 14
    for k in range(rungs):
        y = 80.0 + k * 340.0 / (rungs - 1)
        points[f"{k}a"], points[f"{k}b"] = (318.0, y), (322.0, y)
        for side in "ab":
            above = [f"{k - 1}a", f"{k - 1}b"] if k else ["G"]
            edges += [(name, f"{k}{side}", "outline") for name in above]
    edges += [(f"{rungs - 1}{side}", "L", "outline") for side in "ab"]
    with pytest.raises(TopologyError, match="a tangle, not layers"):
        analyse(drawn_features(points, edges))
