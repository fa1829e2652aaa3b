"""An OpenNI2 depth sensor (Asus Xtion, PrimeSense Carmine: the seed paper's class).

OpenNI2 reports no focal length, only the stream's fields of view; its own
depth-to-world conversion takes the principal point at the image centre and
``f = (size / 2) / tan(fov / 2)``, and so does this adapter. Depth comes in the
video mode's unit (1 mm or 100 um) and is converted to metres; the pose is the
config's ``camera.pose_in_base``.

Manual check on a real cell (one frame, its size, intrinsics and depth range)::

    python -m unfold_towel.robots.real --config CELL.yaml --camera-only
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from unfold_towel.configs.cell import CameraDevice
from unfold_towel.errors import HardwareError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import CameraIntrinsics, HomogeneousMatrix
from unfold_towel.robots.vendor import vendor


def intrinsics_from_fov(
    width: int, height: int, horizontal_fov_rad: float, vertical_fov_rad: float
) -> CameraIntrinsics:
    return CameraIntrinsics(
        width_in_pixels=width,
        height_in_pixels=height,
        fx_in_pixels=(width / 2.0) / math.tan(horizontal_fov_rad / 2.0),
        fy_in_pixels=(height / 2.0) / math.tan(vertical_fov_rad / 2.0),
        cx_in_pixels=width / 2.0,
        cy_in_pixels=height / 2.0,
    )


class OpenNICamera:
    """The DepthCamera protocol over a started OpenNI2 depth stream."""

    def __init__(
        self, openni2: Any, stream: Any, camera_in_base: HomogeneousMatrix, frame_id: str
    ) -> None:
        self._openni2, self.stream = openni2, stream
        self.camera_in_base = np.array(camera_in_base, dtype=np.float64)
        self.frame_id = frame_id
        mode = stream.get_video_mode()
        units = (
            (openni2.PIXEL_FORMAT_DEPTH_1_MM, 1e-3),
            (openni2.PIXEL_FORMAT_DEPTH_100_UM, 1e-4),
        )
        found = [metres for pixel_format, metres in units if mode.pixelFormat == pixel_format]
        if not found:
            raise HardwareError(f"the OpenNI stream's format {mode.pixelFormat!r} is not depth")
        self.metres_per_unit = found[0]
        self.intrinsics = intrinsics_from_fov(
            int(mode.resolutionX),
            int(mode.resolutionY),
            float(stream.get_horizontal_fov()),
            float(stream.get_vertical_fov()),
        )

    def capture(self, timeout_s: float) -> DepthFrame:
        ready = self._openni2.wait_for_any_stream([self.stream], timeout_s)
        if ready is None:
            raise HardwareError(f"no OpenNI depth frame within {timeout_s:g} s")
        frame = self.stream.read_frame()
        size = (self.intrinsics.height_in_pixels, self.intrinsics.width_in_pixels)
        if (frame.height, frame.width) != size:
            raise HardwareError(f"OpenNI frame is {frame.width}x{frame.height}, expected mode size")
        raw = np.frombuffer(bytes(frame.get_buffer_as_uint16()), dtype=np.uint16).reshape(size)
        return DepthFrame(
            depth_m=(raw.astype(np.float32) * np.float32(self.metres_per_unit)),
            intrinsics=self.intrinsics,
            camera_in_base=self.camera_in_base,
            frame_id=self.frame_id,
            stamp_s=float(frame.timestamp) / 1e6,
        )


def open_openni(
    device: CameraDevice, camera_in_base: HomogeneousMatrix, frame_id: str
) -> OpenNICamera:
    openni = vendor("openni")
    openni2 = openni.openni2
    try:
        openni2.initialize()
        sensor = (
            openni2.Device(device.serial.encode()) if device.serial else openni2.Device.open_any()
        )
        stream = sensor.create_depth_stream()
        stream.set_video_mode(
            openni2.VideoMode(
                pixelFormat=openni2.PIXEL_FORMAT_DEPTH_1_MM,
                resolutionX=device.width,
                resolutionY=device.height,
                fps=device.fps,
            )
        )
        stream.start()
    except Exception as error:  # the SDK raises its own OpenNIError or OSError for the library
        which = device.serial or "any OpenNI device"
        raise HardwareError(
            f"cannot open {which} ({str(error).splitlines()[0] if str(error) else error!r}): "
            "is libOpenNI2 installed, the sensor plugged in and the mode supported?"
        ) from None
    return OpenNICamera(openni2, stream, camera_in_base, frame_id)
