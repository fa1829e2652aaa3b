"""``unfold-towel infer``: perception and topology on one recorded frame, timed by stage.

The one place that joins the two rooms for an offline frame; the command line
only reads and writes files around it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.corners import CornerCandidate, corner_candidates
from unfold_towel.perception.detect import detect
from unfold_towel.perception.features import TowelFeatures
from unfold_towel.perception.segmentation import Segmentation
from unfold_towel.topology.result import TopologyResult, infer_topology
from unfold_towel.topology.surface import layer_coverage, towel_coordinates


@dataclass(frozen=True)
class Perceived:
    features: TowelFeatures
    segmentation: Segmentation
    corners: tuple[CornerCandidate, ...]
    """Where a cloth corner shows, most corner-like first: what is left to go on when
    the layers do not account for the towel."""
    time_ms: float


@dataclass(frozen=True)
class Inference:
    features: TowelFeatures
    result: TopologyResult
    towel_xy_m: npt.NDArray[np.float32]
    """(h, w, 2) estimated towel coordinates of every visible towel pixel, NaN elsewhere."""
    corners: tuple[CornerCandidate, ...] = ()
    coverage: float = 0.0
    """Intersection over union of the layers with the segmented towel."""


def gravity_in_camera(frame: DepthFrame) -> FloatArray:
    """Gravity in the optical frame, from the camera's pose in the (z-up) base frame."""
    down: FloatArray = frame.camera_in_base[:3, :3].T @ np.array([0.0, 0.0, -1.0])
    return down


def perceive(
    frame: DepthFrame, grasp_pixel: tuple[float, float], grasp_point: FloatArray | None
) -> Perceived:
    start = time.perf_counter()
    features, segmentation = detect(frame, grasp_pixel, grasp_point)
    corners = tuple(corner_candidates(frame, segmentation))
    return Perceived(features, segmentation, corners, (time.perf_counter() - start) * 1000.0)


def analyse_perceived(frame: DepthFrame, perceived: Perceived) -> Inference:
    start = time.perf_counter()
    result = infer_topology(perceived.features, gravity_in_camera(frame))
    analysed = time.perf_counter()
    mask = perceived.segmentation.mask
    towel_xy = towel_coordinates(
        result.analysis, result.analysis.best, frame.points_camera_m(), mask
    )
    done = time.perf_counter()
    timed = replace(
        result,
        time_ms={
            "perception": perceived.time_ms,
            **result.time_ms,
            "topology": (analysed - start) * 1000.0,
            "towel_coordinates": (done - analysed) * 1000.0,
        },
    )
    return Inference(
        features=perceived.features,
        result=timed,
        towel_xy_m=towel_xy,
        corners=perceived.corners,
        coverage=layer_coverage(result.analysis, mask),
    )


def infer(
    frame: DepthFrame, grasp_pixel: tuple[float, float], grasp_point: FloatArray | None
) -> Inference:
    return analyse_perceived(frame, perceive(frame, grasp_pixel, grasp_point))
