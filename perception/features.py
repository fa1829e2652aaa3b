"""What perception hands to topology: edges, junctions and the grasp pixel.

Pure values with a JSON form, so that a recorded frame's features can be
inspected, stored and fed to topology without rerunning perception.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np
from unfold_towel.geometry import FloatArray


class EdgeClass(Enum):
    """The seed paper's four edge classes, in the image with gravity pointing down.

    LEFT edges run down and to the left ("/"), RIGHT edges down and to the
    right ("\\").
    """

    VERTICAL = "vertical"
    LEFT = "left"
    RIGHT = "right"
    HORIZONTAL = "horizontal"


class EdgeKind(Enum):
    OUTLINE = "outline"
    """A stretch of the towel's own border."""
    FOLD = "fold"
    """A line where the towel turns over onto itself."""


@dataclass(frozen=True)
class Edge:
    """A straight or gently bent stretch of layer border, upper end first."""

    pixels: FloatArray
    """(k, 2) polyline (u, v), k >= 2, ordered from the upper end down."""
    points_camera_m: FloatArray
    """(k, 3) the same polyline in the camera's optical frame."""
    edge_class: EdgeClass
    kind: EdgeKind
    silhouette: bool
    """On the towel's silhouette (against what lies behind it), not inside it."""
    confidence: float
    """0..1: how much of the edge's length the evidence supports, and how strongly."""
    reaches_grasp: bool = False
    """Runs up to the grasp point: its top is at the fingers and it points there, or it is a
    vertical edge whose hidden upper part is taken to (Section II-B)."""

    @property
    def length_px(self) -> float:
        return float(np.sum(np.linalg.norm(np.diff(self.pixels, axis=0), axis=1)))

    @property
    def upper(self) -> FloatArray:
        end: FloatArray = self.pixels[0]
        return end

    @property
    def lower(self) -> FloatArray:
        end: FloatArray = self.pixels[-1]
        return end


@dataclass(frozen=True)
class Junction:
    """Where edges meet: a layer corner, or an edge ending at another."""

    pixel: tuple[float, float]
    point_camera_m: tuple[float, float, float]
    edges: tuple[int, ...]
    """Indices into TowelFeatures.edges."""


@dataclass(frozen=True)
class TowelFeatures:
    edges: tuple[Edge, ...]
    junctions: tuple[Junction, ...]
    grasp_pixel: tuple[float, float]
    grasp_point_camera_m: tuple[float, float, float]
    image_size: tuple[int, int]
    """(width, height) of the frame the features come from."""
    towel_pixels: int
    """Size of the segmented towel surface, for a quick plausibility check."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "image_size": list(self.image_size),
            "grasp_pixel": list(self.grasp_pixel),
            "grasp_point_camera_m": list(self.grasp_point_camera_m),
            "towel_pixels": self.towel_pixels,
            "edges": [
                {
                    "pixels": _rounded(e.pixels, 2),
                    "points_camera_m": _rounded(e.points_camera_m, 4),
                    "class": e.edge_class.value,
                    "kind": e.kind.value,
                    "silhouette": e.silhouette,
                    "confidence": round(e.confidence, 3),
                    "reaches_grasp": e.reaches_grasp,
                }
                for e in self.edges
            ],
            "junctions": [
                {
                    "pixel": [round(x, 2) for x in j.pixel],
                    "point_camera_m": [round(x, 4) for x in j.point_camera_m],
                    "edges": list(j.edges),
                }
                for j in self.junctions
            ],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TowelFeatures:
        return cls(
            edges=tuple(
                Edge(
                    pixels=np.asarray(e["pixels"], dtype=float),
                    points_camera_m=np.asarray(e["points_camera_m"], dtype=float),
                    edge_class=EdgeClass(e["class"]),
                    kind=EdgeKind(e["kind"]),
                    silhouette=bool(e["silhouette"]),
                    confidence=float(e["confidence"]),
                    reaches_grasp=bool(e["reaches_grasp"]),
                )
                for e in data["edges"]
            ),
            junctions=tuple(
                Junction(
                    pixel=_pair(j["pixel"]),
                    point_camera_m=_triple(j["point_camera_m"]),
                    edges=tuple(int(i) for i in j["edges"]),
                )
                for j in data["junctions"]
            ),
            grasp_pixel=_pair(data["grasp_pixel"]),
            grasp_point_camera_m=_triple(data["grasp_point_camera_m"]),
            image_size=(int(data["image_size"][0]), int(data["image_size"][1])),
            towel_pixels=int(data["towel_pixels"]),
        )


def _rounded(array: FloatArray, digits: int) -> list[list[float]]:
    return [[round(float(x), digits) for x in row] for row in array]


def _pair(values: list[float]) -> tuple[float, float]:
    return (float(values[0]), float(values[1]))


def _triple(values: list[float]) -> tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))
