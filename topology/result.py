"""One call from features to everything topology knows, and its JSON form (a contract:
the README documents it field by field)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.features import TowelFeatures
from unfold_towel.topology.analysis import LEVEL_GRAVITY_CAMERA, Analysis, analyse
from unfold_towel.topology.configuration import Configuration
from unfold_towel.topology.grasp import GraspTarget, Regrasp, plan_grasp

SCHEMA_VERSION = 1


@dataclass(frozen=True)
class TopologyResult:
    analysis: Analysis
    grasp: GraspTarget | None
    regrasp: Regrasp | None
    time_ms: dict[str, float]

    def to_dict(self) -> dict[str, Any]:
        a = self.analysis
        graph = a.graph
        return {
            "schema_version": SCHEMA_VERSION,
            "towel_size_m": _round(a.best.size_m, 4),
            "upper_side": a.best.upper_side,
            "tie": a.tied,
            "search_complete": a.search_complete,
            "layers": [
                {
                    "shape": layer.shape,
                    "corners_pixel": [_round(graph.pixels[n], 1) for n in layer.nodes],
                    "corners_camera_m": [_round(graph.points_camera_m[n], 4) for n in layer.nodes],
                    "edges": sorted({graph.links[k].edge for k in layer.links} - {-1}),
                    "from_grasp": graph.grasp in layer.nodes,
                    "diagonal": i == a.diagonal_layer,
                }
                for i, layer in enumerate(a.layers)
            ],
            "configurations": [
                _configuration(a, rank, c) for rank, c in enumerate(a.configurations, start=1)
            ],
            "edge_labels": {str(k): v for k, v in a.edge_labels(a.best).items()},
            "grasp": None if self.grasp is None else _grasp(self.grasp),
            "regrasp": None
            if self.regrasp is None
            else {
                "pixel": _round(self.regrasp.pixel, 1),
                "point_camera_m": _round(self.regrasp.point_camera_m, 4),
                "towel_coords_m": _round(self.regrasp.towel_coords_m, 4),
                "reason": self.regrasp.reason,
            },
            "time_ms": {k: round(v, 3) for k, v in self.time_ms.items()},
        }


def infer_topology(
    features: TowelFeatures, gravity_camera: FloatArray = LEVEL_GRAVITY_CAMERA
) -> TopologyResult:
    """Layers, configurations, labels and the grasp target of one feature set, timed."""
    start = time.perf_counter()
    analysis = analyse(features, gravity_camera)
    analysed = time.perf_counter()
    grasp, regrasp = plan_grasp(analysis)
    done = time.perf_counter()
    return TopologyResult(
        analysis=analysis,
        grasp=grasp,
        regrasp=regrasp,
        time_ms={
            "configuration": (analysed - start) * 1000.0,
            "grasp": (done - analysed) * 1000.0,
        },
    )


def _configuration(a: Analysis, rank: int, c: Configuration) -> dict[str, Any]:
    return {
        "rank": rank,
        "score": round(c.score, 4),
        "cost": round(c.cost, 4),
        "indicators": {k: round(v, 3) for k, v in c.indicators.items()},
        "towel_size_m": _round(c.size_m, 4),
        "upper_side": c.upper_side,
        "placements": [
            {
                "layer": p.layer,
                "how": p.how,
                "against": p.parent,
                "polygon_towel_m": [_round(v, 4) for v in a.layer_polygon_m(c, p.layer)],
            }
            for p in c.placements
        ],
        "edge_labels": {str(k): v for k, v in a.edge_labels(c).items()},
    }


def _grasp(g: GraspTarget) -> dict[str, Any]:
    return {
        "pixel": _round(g.pixel, 1),
        "point_camera_m": _round(g.point_camera_m, 4),
        "approach": _round(g.approach, 4),
        "towel_coords_m": _round(g.towel_coords_m, 4),
        "corner": g.corner,
        "distance_to_corner_m": round(g.distance_to_corner_m, 4),
        "confidence": round(g.confidence, 3),
        "edge": g.edge,
    }


def _round(values: Any, digits: int) -> list[float]:
    return [round(float(x), digits) for x in np.asarray(values, dtype=np.float64).reshape(-1)]
