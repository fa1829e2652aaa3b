"""Layered frames analysed from the generator's true features: the benchmark's
ground-truth input, shared by the tests of each topology step."""

from __future__ import annotations

from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.truth import SimulatedFrame
from unfold_towel.tasks.hold import grasp_from_cell
from unfold_towel.tasks.infer import gravity_in_camera
from unfold_towel.tasks.truth_features import truth_features
from unfold_towel.topology.analysis import Analysis, analyse


def analysed_from_truth(config: CellConfig, simulated: SimulatedFrame) -> Analysis:
    """The frame analysed from the generator's true features, as the benchmark does."""
    frame = simulated.frame
    pixel, point = grasp_from_cell(config, frame.camera_in_base)
    size = (frame.intrinsics.width_in_pixels, frame.intrinsics.height_in_pixels)
    features = truth_features(simulated.truth, pixel, point, size)
    return analyse(features, gravity_in_camera(frame))
