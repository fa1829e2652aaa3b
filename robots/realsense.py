"""An Intel RealSense depth camera through pyrealsense2.

Each frame is converted on the one path both a live pipeline and the SDK's
software device share: depth in the frame's own units (the device's depth
scale) to metres, the stream profile's intrinsics to the project's pinhole
model, the frame's timestamp (ms) to seconds. The camera's pose is the config's
``camera.pose_in_base`` (the hand-eye result), never a guess in code.

Manual check on a real cell (one frame, its size, intrinsics and depth range)::

    python -m unfold_towel.robots.real --config CELL.yaml --camera-only
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from unfold_towel.configs.cell import CameraDevice
from unfold_towel.errors import HardwareError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import CameraIntrinsics, HomogeneousMatrix
from unfold_towel.robots.vendor import vendor

DISTORTION_TOLERANCE = 1e-6


class FrameSource(Protocol):
    """A pyrealsense2 pipeline or syncer: both hand out framesets."""

    def wait_for_frames(self, timeout_ms: int) -> Any: ...


def intrinsics_from(profile: Any) -> CameraIntrinsics:
    """The stream profile's intrinsics as the project's pinhole model. A depth stream with
    real distortion coefficients is refused: depth here is taken as rectified."""
    rs = vendor("pyrealsense2")
    intrinsics = profile.as_video_stream_profile().get_intrinsics()
    coefficients = np.asarray(intrinsics.coeffs, dtype=float)
    if intrinsics.model != rs.distortion.none and np.any(
        np.abs(coefficients) > DISTORTION_TOLERANCE
    ):
        raise HardwareError(
            f"the RealSense depth stream has {intrinsics.model} distortion "
            f"{coefficients.tolist()}; use a rectified depth stream (the camera model is "
            "pinhole)"
        )
    return CameraIntrinsics(
        width_in_pixels=int(intrinsics.width),
        height_in_pixels=int(intrinsics.height),
        fx_in_pixels=float(intrinsics.fx),
        fy_in_pixels=float(intrinsics.fy),
        cx_in_pixels=float(intrinsics.ppx),
        cy_in_pixels=float(intrinsics.ppy),
    )


def depth_frame(frames: Any, camera_in_base: HomogeneousMatrix, frame_id: str) -> DepthFrame:
    """A frameset's depth frame as a :class:`DepthFrame` in metres (0: no return)."""
    depth = frames.get_depth_frame()
    if not depth:
        raise HardwareError("the RealSense frameset holds no depth frame")
    raw = np.asanyarray(depth.get_data())
    metres = (raw.astype(np.float32) * np.float32(depth.get_units())).astype(np.float32)
    return DepthFrame(
        depth_m=metres,
        intrinsics=intrinsics_from(depth.get_profile()),
        camera_in_base=np.array(camera_in_base, dtype=np.float64),
        frame_id=frame_id,
        stamp_s=float(depth.get_timestamp()) / 1000.0,
    )


class RealSenseCamera:
    """The DepthCamera protocol over a frame source (a started pipeline on a real cell)."""

    def __init__(
        self, source: FrameSource, camera_in_base: HomogeneousMatrix, frame_id: str
    ) -> None:
        self.source = source
        self.camera_in_base = np.array(camera_in_base, dtype=np.float64)
        self.frame_id = frame_id

    def capture(self, timeout_s: float) -> DepthFrame:
        try:
            frames = self.source.wait_for_frames(max(int(timeout_s * 1000), 1))
        except RuntimeError as error:
            raise HardwareError(f"no RealSense frame within {timeout_s:g} s ({error})") from None
        return depth_frame(frames, self.camera_in_base, self.frame_id)


def open_realsense(
    device: CameraDevice, camera_in_base: HomogeneousMatrix, frame_id: str
) -> RealSenseCamera:
    """Start the depth stream of the configured (or the first) RealSense."""
    rs = vendor("pyrealsense2")
    serials = [d.get_info(rs.camera_info.serial_number) for d in rs.context().query_devices()]
    if not serials or (device.serial and device.serial not in serials):
        which = f"serial {device.serial}" if device.serial else "RealSense"
        raise HardwareError(
            f"no {which} on USB (found: {', '.join(serials) or 'none'}): is it plugged in, "
            "and the serial in devices.camera.serial right?"
        )
    config = rs.config()
    if device.serial:
        config.enable_device(device.serial)
    config.enable_stream(rs.stream.depth, device.width, device.height, rs.format.z16, device.fps)
    pipeline = rs.pipeline()
    try:
        pipeline.start(config)
    except RuntimeError as error:
        which = f"serial {device.serial}" if device.serial else "any RealSense"
        raise HardwareError(
            f"cannot start the depth stream of {which} at {device.width}x{device.height} "
            f"{device.fps} fps ({error}): is it plugged into USB 3 and the mode supported?"
        ) from None
    return RealSenseCamera(pipeline, camera_in_base, frame_id)
