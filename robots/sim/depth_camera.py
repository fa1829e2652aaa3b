"""The simulated depth camera: exact geometry first, then the sensor's imperfections.

Rendering returns the ideal view with everything ground truth needs (which
surface each pixel sees, its towel coordinates); ``capture`` turns the ideal
view into what a real sensor would deliver: noisy depth in whole millimetres,
as OpenNI drivers publish it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from unfold_towel.configs.cell import CameraConfig, CellConfig
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import (
    CameraIntrinsics,
    HomogeneousMatrix,
    invert_pose,
    transform_points,
)
from unfold_towel.robots.sim.raster import face_normals, rasterize
from unfold_towel.robots.sim.scene import SceneMesh, Surface, room_mesh
from unfold_towel.robots.sim.sensor_noise import apply_sensor_model


@dataclass(frozen=True)
class IdealView:
    """What a perfect camera sees; pixel (u, v) at ``[v, u]``."""

    depth_m: npt.NDArray[np.float32]
    """Depth along the optical axis, inf where nothing is seen."""
    surface: npt.NDArray[np.uint8]
    towel_ab: npt.NDArray[np.float32]
    """(h, w, 2) towel coordinates of the visible towel point, NaN elsewhere."""
    incidence_cos: npt.NDArray[np.float32]
    """|cos| of the angle between ray and surface normal, 0 where nothing is seen."""


def render_ideal(
    scene: SceneMesh, camera_in_base: HomogeneousMatrix, intrinsics: CameraIntrinsics
) -> IdealView:
    points = transform_points(invert_pose(camera_in_base), scene.points)
    raster = rasterize(points, scene.faces, intrinsics)
    hit = raster.hit
    surface = np.zeros(raster.face.shape, dtype=np.uint8)
    surface[hit] = scene.surface[raster.face[hit]]
    towel_ab = raster.interpolate(scene.faces, scene.towel_ab).astype(np.float32)
    towel_ab[surface != Surface.TOWEL] = np.nan

    normals = face_normals(points, scene.faces)
    v, u = np.nonzero(hit)
    rays = np.stack(
        [
            (u - intrinsics.cx_in_pixels) / intrinsics.fx_in_pixels,
            (v - intrinsics.cy_in_pixels) / intrinsics.fy_in_pixels,
            np.ones(len(u)),
        ],
        axis=1,
    )
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    incidence = np.zeros(raster.face.shape, dtype=np.float32)
    incidence[hit] = np.abs(np.sum(rays * normals[raster.face[hit]], axis=1))
    return IdealView(raster.depth_m.astype(np.float32), surface, towel_ab, incidence)


def composite(background: IdealView, *views: IdealView) -> IdealView:
    """The nearest surface at every pixel. Later views should be the sparse ones: only
    their nearer pixels are copied over the background.
    """
    depth = background.depth_m.copy()
    surface = background.surface.copy()
    towel_ab = background.towel_ab.copy()
    incidence = background.incidence_cos.copy()
    for view in views:
        nearer = np.nonzero(view.depth_m < depth)
        depth[nearer] = view.depth_m[nearer]
        surface[nearer] = view.surface[nearer]
        towel_ab[nearer] = view.towel_ab[nearer]
        incidence[nearer] = view.incidence_cos[nearer]
    return IdealView(depth, surface, towel_ab, incidence)


_ROOM_VIEWS: dict[str, IdealView] = {}


def room_view(cell: CellConfig) -> IdealView:
    """The table and floor as the cell's camera sees them: they never move, so render once."""
    key = cell.model_dump_json(include={"camera", "table"})
    if key not in _ROOM_VIEWS:
        _ROOM_VIEWS[key] = render_ideal(
            room_mesh(cell), cell.camera.pose_in_base.matrix, cell.camera.camera_info.intrinsics
        )
    return _ROOM_VIEWS[key]


def capture(
    view: IdealView, camera: CameraConfig, rng: np.random.Generator, stamp_s: float
) -> DepthFrame:
    """What the cell's camera delivers of an ideal view: its sensor model applied."""
    intrinsics = camera.camera_info.intrinsics
    noisy = apply_sensor_model(view.depth_m, view.incidence_cos, intrinsics, camera.sensor, rng)
    return DepthFrame(
        depth_m=noisy,
        intrinsics=intrinsics,
        camera_in_base=camera.pose_in_base.matrix,
        frame_id=camera.frame_id,
        stamp_s=stamp_s,
    )
