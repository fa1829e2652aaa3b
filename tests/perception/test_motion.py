"""Telling a still towel from a moving one by two frames of the same view."""

from __future__ import annotations

import dataclasses

import numpy as np
from unfold_towel.configs.cell import CellConfig
from unfold_towel.perception.motion import moved_fraction, towel_mask
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.tasks.hold import grasp_from_cell


def test_a_towel_that_swung_a_centimetre_moved_and_one_that_did_not_is_still(
    config: CellConfig,
) -> None:
    """The same layered frame twice, and with the towel 4 pixels (about 1 cm at its
    range) to the side, the gripper where it was."""
    frame = layered_frame(config, 3).frame
    pixel, point = grasp_from_cell(config, frame.camera_in_base)
    grasp = (float(pixel[0]), float(pixel[1]))
    before = towel_mask(frame, grasp, point)
    assert before is not None
    assert moved_fraction(frame, before, frame, before) == 0.0
    below = int(grasp[1]) + 25  # the cloth, not the fingers, swings
    depth = frame.depth_m.copy()
    depth[below:] = np.roll(frame.depth_m[below:], 4, axis=1)
    swung = dataclasses.replace(frame, depth_m=depth)
    after = towel_mask(swung, grasp, point)
    assert after is not None
    assert moved_fraction(frame, before, swung, after) > 0.05


def test_no_towel_in_view_has_no_mask(config: CellConfig) -> None:
    frame = layered_frame(config, 3).frame
    empty = dataclasses.replace(frame, depth_m=np.zeros_like(frame.depth_m))
    pixel, point = grasp_from_cell(config, frame.camera_in_base)
    assert towel_mask(empty, (float(pixel[0]), float(pixel[1])), point) is None
