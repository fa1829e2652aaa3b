"""The camera adapters: RealSense through pyrealsense2's own software device (the SDK's
offline path, the same frame objects a live pipeline delivers); OpenNI2 through a
stand-in for its Python bindings, since an offline OpenNI2 source is an .oni recording
of a real sensor, which no registry ships."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from unfold_towel.errors import HardwareError
from unfold_towel.geometry import pose_from_xyz_rpy
from unfold_towel.robots.openni import OpenNICamera
from unfold_towel.robots.realsense import RealSenseCamera

rs = pytest.importorskip(
    "pyrealsense2", reason="pyrealsense2 not installed: pip install '.[realsense]'"
)

W, H = 64, 48
POSE = pose_from_xyz_rpy((2.1, 0.0, 1.0), (-math.pi / 2, 0.0, math.pi / 2))


def _software_camera(coeffs: list[float]) -> tuple[Any, Any, Any]:
    """A software RealSense with one z16 depth stream, 0.25 mm depth units."""
    device = rs.software_device()
    sensor = device.add_sensor("Depth")
    intrinsics = rs.intrinsics()
    intrinsics.width, intrinsics.height = W, H
    intrinsics.ppx, intrinsics.ppy, intrinsics.fx, intrinsics.fy = 31.7, 24.2, 57.0, 57.5
    intrinsics.model = rs.distortion.brown_conrady
    intrinsics.coeffs = coeffs
    stream = rs.video_stream()
    stream.type, stream.index, stream.uid = rs.stream.depth, 0, 0
    stream.width, stream.height, stream.fps, stream.bpp = W, H, 30, 2
    stream.fmt, stream.intrinsics = rs.format.z16, intrinsics
    profile = sensor.add_video_stream(stream)
    sensor.add_read_only_option(rs.option.depth_units, 0.00025)
    syncer = rs.syncer()
    sensor.open(profile)
    sensor.start(syncer)
    return device, sensor, (syncer, profile)


def _push(sensor: Any, profile: Any, depth: np.ndarray, stamp_ms: float) -> None:
    frame = rs.software_video_frame()
    frame.pixels = depth
    frame.bpp, frame.stride = 2, W * 2
    frame.timestamp, frame.frame_number = stamp_ms, 1
    frame.domain = rs.timestamp_domain.system_time
    frame.profile = profile.as_video_stream_profile()
    frame.depth_units = 0.00025
    sensor.on_video_frame(frame)


def test_a_realsense_frame_becomes_metres_with_the_device_intrinsics_and_configured_pose() -> None:
    device, sensor, (syncer, profile) = _software_camera([0.0] * 5)
    camera = RealSenseCamera(syncer, POSE, "camera_depth_optical_frame")
    raw = np.full((H, W), 6000, dtype=np.uint16)  # 1.5 m at 0.25 mm per unit
    raw[10, 20] = 0  # no return
    _push(sensor, profile, raw, 2500.0)
    frame = camera.capture(2.0)
    assert frame.depth_m.dtype == np.float32
    assert frame.depth_m[0, 0] == pytest.approx(1.5, abs=1e-6)
    assert frame.depth_m[10, 20] == 0.0
    k = frame.intrinsics
    assert (k.width_in_pixels, k.height_in_pixels) == (W, H)
    assert (k.fx_in_pixels, k.fy_in_pixels, k.cx_in_pixels, k.cy_in_pixels) == pytest.approx(
        (57.0, 57.5, 31.7, 24.2), abs=1e-5
    )
    np.testing.assert_array_equal(frame.camera_in_base, POSE)
    assert frame.stamp_s == pytest.approx(2.5)
    del device


def test_a_realsense_stream_with_real_distortion_is_refused() -> None:
    device, sensor, (syncer, profile) = _software_camera([0.1, 0.0, 0.0, 0.0, 0.0])
    _push(sensor, profile, np.full((H, W), 4000, dtype=np.uint16), 10.0)
    with pytest.raises(HardwareError, match="rectified depth stream"):
        RealSenseCamera(syncer, POSE, "cam").capture(2.0)
    del device


def test_a_silent_realsense_times_out_with_a_hardware_error() -> None:
    device, _, (syncer, _) = _software_camera([0.0] * 5)
    with pytest.raises(HardwareError, match=r"no RealSense frame within 0\.2 s"):
        RealSenseCamera(syncer, POSE, "cam").capture(0.2)
    del device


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
