"""The RealSense adapter through pyrealsense2's own software device: the SDK's offline
path, the same frame objects a live pipeline delivers."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from unfold_towel.errors import HardwareError
from unfold_towel.geometry import pose_from_xyz_rpy
from unfold_towel.robots.realsense import RealSenseCamera

# ImportError too: the wheel installs, but loads only where libusb-1.0 is on the machine.
rs = pytest.importorskip(
    "pyrealsense2",
    reason="pyrealsense2 not importable: pip install '.[realsense]' (it needs libusb-1.0)",
    exc_type=ImportError,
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
