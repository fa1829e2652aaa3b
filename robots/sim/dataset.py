"""Simulated frames on disk, one folder per frame, written whole or not at all.

Per frame ``DIR/NNNNNN/``: ``depth.png`` (16-bit, millimetres, 0 = invalid),
``camera.yaml`` (ROS camera_info plus the frame id, stamp and camera pose in
the base frame), ``truth.json`` (ground truth), ``towel_ab.npz`` (per-pixel
towel coordinates, compressed float32, NaN off the towel) and ``preview.png``.
A frame is assembled in a hidden folder and renamed into place, so a reader
never meets half a frame.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml
from pydantic import ValidationError
from unfold_towel.configs.cell import CameraInfo
from unfold_towel.errors import UnfoldTowelError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import CameraIntrinsics
from unfold_towel.robots.sim.truth import CornerTruth, EdgeTruth, FrameTruth, LayerTruth

FORMAT_VERSION = 2
LEVEL_CAMERA_IN_BASE = np.array(
    [[0.0, 0.0, 1.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)
"""A level camera at the base origin, looking along x: for camera files that give no pose,
taken to mean the image's down is gravity's."""


class DatasetError(UnfoldTowelError):
    """A dataset folder that cannot be written or read."""


def prepare_output(out: Path) -> None:
    """Create ``out`` if needed and prove it is writable before any frame is simulated."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=".probe-"):
            pass
    except OSError as error:
        raise DatasetError(f"cannot write to output folder {out}: {error.strerror}") from None


def write_frame(out: Path, index: int, frame: DepthFrame, truth: FrameTruth) -> Path:
    final = out / f"{index:06d}"
    staging = Path(tempfile.mkdtemp(dir=out, prefix=f".{index:06d}-"))
    try:
        _imwrite(staging / "depth.png", depth_millimetres(frame))
        (staging / "camera.yaml").write_text(yaml.safe_dump(camera_dict(frame), sort_keys=False))
        (staging / "truth.json").write_text(json.dumps(_truth_dict(truth), indent=1))
        np.savez_compressed(staging / "towel_ab.npz", towel_ab=truth.towel_ab.astype(np.float32))
        _imwrite(staging / "preview.png", preview(frame, truth))
        staging.chmod(0o755)
        if final.exists():
            shutil.rmtree(final)
        os.replace(staging, final)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return final


def depth_millimetres(frame: DepthFrame) -> np.ndarray:
    """The frame as a 16-bit millimetre image, as OpenNI drivers publish depth."""
    millimetres = np.round(frame.depth_m.astype(np.float64) * 1000.0)
    if millimetres.max(initial=0) > np.iinfo(np.uint16).max:
        raise DatasetError("depth beyond 65.535 m cannot be stored as 16-bit millimetres")
    return millimetres.astype(np.uint16)


def read_frame(folder: Path) -> tuple[DepthFrame, FrameTruth]:
    return read_depth_frame(folder / "depth.png", folder / "camera.yaml"), read_truth(folder)


def read_depth_m(depth_png: Path) -> np.ndarray:
    """A 16-bit millimetre depth image (:func:`depth_millimetres`) as float32 metres."""
    millimetres = cv2.imread(str(depth_png), cv2.IMREAD_UNCHANGED)
    if millimetres is None:
        raise DatasetError(f"cannot read depth image {depth_png}")
    if millimetres.dtype != np.uint16 or millimetres.ndim != 2:
        raise DatasetError(f"{depth_png} is not a single-channel 16-bit depth image")
    return (millimetres.astype(np.float64) / 1000.0).astype(np.float32)


def read_depth_frame(depth_png: Path, camera_yaml: Path) -> DepthFrame:
    depth_m = read_depth_m(depth_png)
    try:
        camera = yaml.safe_load(camera_yaml.read_text())
        info = CameraInfo.model_validate(camera["camera_info"])
        pose = camera.get("camera_in_base")
        camera_in_base = (
            LEVEL_CAMERA_IN_BASE if pose is None else np.array(pose, dtype=np.float64).reshape(4, 4)
        )
        frame_id, stamp_s = str(camera["frame_id"]), float(camera["stamp_s"])
    except OSError as error:
        raise DatasetError(f"cannot read camera file {camera_yaml}: {error.strerror}") from None
    except ValidationError as error:
        first = error.errors(include_url=False)[0]
        key = ".".join(str(part) for part in ("camera_info", *first["loc"]))
        message = str(first["msg"]).removeprefix("Value error, ")
        raise DatasetError(f"{camera_yaml}: {key}: {message}") from None
    except (yaml.YAMLError, KeyError, TypeError, ValueError) as error:
        detail = f"missing key {error}" if isinstance(error, KeyError) else str(error)
        raise DatasetError(
            f"{camera_yaml} is not a camera file: {detail.splitlines()[0]}"
        ) from None
    intrinsics: CameraIntrinsics = info.intrinsics
    return DepthFrame(
        depth_m=depth_m,
        intrinsics=intrinsics,
        camera_in_base=camera_in_base,
        frame_id=frame_id,
        stamp_s=stamp_s,
    )


def read_truth(folder: Path) -> FrameTruth:
    data = json.loads((folder / "truth.json").read_text())
    with np.load(folder / "towel_ab.npz") as arrays:
        towel_ab = arrays["towel_ab"]
    return FrameTruth(
        towel_size_m=tuple(data["towel_size_m"]),
        held_corner=data["held_corner"],
        gripper_pixel=tuple(data["gripper_pixel"]),
        corners=tuple(
            CornerTruth(
                name=c["name"],
                towel_ab=tuple(c["towel_ab"]),
                position_in_base=tuple(c["position_in_base"]),
                pixel=None if c["pixel"] is None else tuple(c["pixel"]),
                visible=c["visible"],
            )
            for c in data["corners"]
        ),
        towel_ab=towel_ab,
        layers=tuple(
            LayerTruth(np.array(layer["polygon_ab"], dtype=np.float64), layer["rank"])
            for layer in data["layers"]
        ),
        edges=tuple(
            EdgeTruth(
                kind=e["kind"],
                pixels=np.array(e["pixels"], dtype=np.float64),
                points_in_camera=np.array(e["points_in_camera"], dtype=np.float64),
                towel_ab=np.array(e["towel_ab"], dtype=np.float64),
                layer=e["layer"],
            )
            for e in data["edges"]
        ),
        junctions=np.array(data["junctions"], dtype=np.float64).reshape(-1, 2),
        source=data["source"],
    )


def preview(frame: DepthFrame, truth: FrameTruth) -> np.ndarray:
    """Depth in colour, ground-truth edges and corners drawn over it."""
    depth = frame.depth_m
    valid = depth > 0
    lo, hi = np.percentile(depth[valid], [2, 98]) if valid.any() else (0.0, 1.0)
    scaled = np.clip((depth - lo) / max(hi - lo, 1e-6) * 255, 0, 255).astype(np.uint8)
    image = cv2.applyColorMap(scaled, cv2.COLORMAP_VIRIDIS)
    image[~valid] = 0
    for edge in truth.edges:
        colour = (255, 255, 255) if edge.kind == "outline" else (0, 0, 255)
        points = np.round(edge.pixels).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(image, [points], False, colour, 1, cv2.LINE_AA)
    for junction in np.round(truth.junctions).astype(int):
        cv2.rectangle(image, tuple(junction - 3), tuple(junction + 3), (0, 255, 0), 1)
    for corner in truth.corners:
        if corner.pixel is not None:
            centre = (round(corner.pixel[0]), round(corner.pixel[1]))
            cv2.circle(image, centre, 5, (255, 0, 255) if corner.visible else (90, 90, 90), 1)
    grip = (round(truth.gripper_pixel[0]), round(truth.gripper_pixel[1]))
    cv2.drawMarker(image, grip, (0, 165, 255), cv2.MARKER_CROSS, 12, 2)
    return image


def camera_dict(frame: DepthFrame) -> dict[str, Any]:
    k = frame.intrinsics
    matrix = [
        k.fx_in_pixels,
        0.0,
        k.cx_in_pixels,
        0.0,
        k.fy_in_pixels,
        k.cy_in_pixels,
        0.0,
        0.0,
        1.0,
    ]
    return {
        "format_version": FORMAT_VERSION,
        "frame_id": frame.frame_id,
        "stamp_s": float(frame.stamp_s),
        "camera_in_base": [[float(x) for x in row] for row in frame.camera_in_base],
        "camera_info": {
            "image_width": k.width_in_pixels,
            "image_height": k.height_in_pixels,
            "camera_name": "depth",
            "camera_matrix": {"rows": 3, "cols": 3, "data": matrix},
            "distortion_model": "plumb_bob",
            "distortion_coefficients": {"rows": 1, "cols": 5, "data": [0.0] * 5},
        },
    }


def _truth_dict(truth: FrameTruth) -> dict[str, Any]:
    return {
        "format_version": FORMAT_VERSION,
        "source": truth.source,
        "towel_size_m": list(truth.towel_size_m),
        "held_corner": truth.held_corner,
        "gripper_pixel": list(truth.gripper_pixel),
        "corners": [
            {
                "name": c.name,
                "towel_ab": list(c.towel_ab),
                "position_in_base": list(c.position_in_base),
                "pixel": None if c.pixel is None else list(c.pixel),
                "visible": c.visible,
            }
            for c in truth.corners
        ],
        "layers": [
            {"polygon_ab": layer.polygon_ab.tolist(), "rank": layer.rank} for layer in truth.layers
        ],
        "edges": [
            {
                "kind": e.kind,
                "pixels": e.pixels.tolist(),
                "points_in_camera": e.points_in_camera.tolist(),
                "towel_ab": e.towel_ab.tolist(),
                "layer": e.layer,
            }
            for e in truth.edges
        ],
        "junctions": truth.junctions.tolist(),
    }


def _imwrite(path: Path, image: np.ndarray) -> None:
    if not cv2.imwrite(str(path), image):
        raise DatasetError(f"cannot write {path}")
