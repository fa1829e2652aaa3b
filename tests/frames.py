"""Frames saved under the tests' data folders, read back for checks that run offline."""

from __future__ import annotations

from pathlib import Path

from unfold_towel.configs.cell import CellConfig
from unfold_towel.frame import DepthFrame
from unfold_towel.robots.sim.dataset import read_depth_m


def saved_frame(config: CellConfig, png: Path) -> DepthFrame:
    """A frame of the default camera saved as 16-bit millimetres (a simulated capture)."""
    camera = config.camera
    return DepthFrame(
        read_depth_m(png),
        camera.camera_info.intrinsics,
        camera.pose_in_base.matrix,
        camera.frame_id,
        0.0,
    )
