"""The OpenNI2 adapter through a stand-in for its Python bindings: an offline OpenNI2
source is an .oni recording of a real sensor, which no registry ships."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from unfold_towel.errors import HardwareError
from unfold_towel.geometry import pose_from_xyz_rpy
from unfold_towel.robots.openni import OpenNICamera

W, H = 64, 48
POSE = pose_from_xyz_rpy((2.1, 0.0, 1.0), (-math.pi / 2, 0.0, math.pi / 2))


class _Stream:
    def __init__(self, pixel_format: str) -> None:
        self.pixel_format = pixel_format
        self.raw = np.full((H, W), 15000, dtype=np.uint16)

    def get_video_mode(self) -> Any:
        return SimpleNamespace(pixelFormat=self.pixel_format, resolutionX=W, resolutionY=H, fps=30)

    def get_horizontal_fov(self) -> float:
        return 1.0225  # the Xtion's 58.6 degrees

    def get_vertical_fov(self) -> float:
        return 0.7944

    def read_frame(self) -> Any:
        data = self.raw.tobytes()
        return SimpleNamespace(
            width=W, height=H, timestamp=3_250_000, get_buffer_as_uint16=lambda: data
        )


OPENNI2 = SimpleNamespace(
    PIXEL_FORMAT_DEPTH_1_MM="1mm",
    PIXEL_FORMAT_DEPTH_100_UM="100um",
    wait_for_any_stream=lambda streams, timeout: streams[0],
)


def test_an_openni_frame_becomes_metres_with_intrinsics_from_its_fields_of_view() -> None:
    stream = _Stream("100um")
    frame = OpenNICamera(OPENNI2, stream, POSE, "cam").capture(1.0)
    assert frame.depth_m[5, 5] == pytest.approx(1.5)  # 15000 x 100 um
    k = frame.intrinsics
    assert k.fx_in_pixels == pytest.approx((W / 2) / math.tan(1.0225 / 2))
    assert k.fy_in_pixels == pytest.approx((H / 2) / math.tan(0.7944 / 2))
    assert (k.cx_in_pixels, k.cy_in_pixels) == (W / 2, H / 2)
    assert frame.stamp_s == pytest.approx(3.25)
    np.testing.assert_array_equal(frame.camera_in_base, POSE)


def test_an_openni_stream_that_is_not_depth_is_refused() -> None:
    with pytest.raises(HardwareError, match="is not depth"):
        OpenNICamera(OPENNI2, _Stream("rgb888"), POSE, "cam")
