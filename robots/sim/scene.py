"""Triangle meshes of what the simulated camera sees, labelled by what they are.

Labels exist for judging and for building ground truth; the frame the
pipeline receives carries depth only.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import numpy.typing as npt
from unfold_towel.arms.cell_urdf import gripper_boxes
from unfold_towel.configs.cell import CellConfig, GripperConfig, TableConfig
from unfold_towel.geometry import (
    FloatArray,
    HomogeneousMatrix,
    IntArray,
    invert_pose,
    transform_points,
)

FLOOR_TILE_M = 0.25


class Surface(IntEnum):
    NOTHING = 0
    TOWEL = 1
    GRIPPER = 2
    TABLE = 3
    FLOOR = 4


@dataclass(frozen=True)
class SceneMesh:
    """Triangles in the base frame, with towel coordinates per vertex (NaN off the towel)."""

    points: FloatArray
    faces: IntArray
    surface: npt.NDArray[np.uint8]
    """(f,) Surface of each triangle."""
    towel_ab: FloatArray

    @classmethod
    def of(cls, points: FloatArray, faces: IntArray, surface: Surface) -> SceneMesh:
        return cls(
            points=points,
            faces=faces,
            surface=np.full(len(faces), surface, dtype=np.uint8),
            towel_ab=np.full((len(points), 2), np.nan),
        )

    @classmethod
    def towel(cls, points: FloatArray, faces: IntArray, towel_ab: FloatArray) -> SceneMesh:
        # Both sides of the cloth are visible: the rasteriser does not cull back faces.
        return cls(points, faces, np.full(len(faces), Surface.TOWEL, dtype=np.uint8), towel_ab)

    @staticmethod
    def merge(meshes: Iterable[SceneMesh]) -> SceneMesh:
        parts = list(meshes)
        offsets = np.cumsum([0] + [len(m.points) for m in parts[:-1]])
        return SceneMesh(
            points=np.concatenate([m.points for m in parts]),
            faces=np.concatenate([m.faces + o for m, o in zip(parts, offsets, strict=True)]),
            surface=np.concatenate([m.surface for m in parts]),
            towel_ab=np.concatenate([m.towel_ab for m in parts]),
        )


_BOX_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
_BOX_FACES = np.array(
    [
        [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
        [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],
    ],
    dtype=np.int64,
)  # fmt: skip


def box(size: Sequence[float], box_in_base: HomogeneousMatrix, surface: Surface) -> SceneMesh:
    corners = _BOX_CORNERS * (np.asarray(size, dtype=np.float64) / 2)
    return SceneMesh.of(transform_points(box_in_base, corners), _BOX_FACES.copy(), surface)


def gripper_mesh(
    gripper: GripperConfig, tcp_in_base: HomogeneousMatrix, opening_m: float
) -> SceneMesh:
    flange_in_base = tcp_in_base @ invert_pose(gripper.tcp_in_flange.matrix)
    parts = []
    for size, centre in gripper_boxes(gripper, opening_m):
        offset = np.eye(4)
        offset[:3, 3] = centre
        parts.append(box(size, flange_in_base @ offset, Surface.GRIPPER))
    return SceneMesh.merge(parts)


def table_mesh(table: TableConfig) -> SceneMesh:
    (x0, x1), (y0, y1) = table.x_range_m, table.y_range_m
    pose = np.eye(4)
    pose[:3, 3] = ((x0 + x1) / 2, (y0 + y1) / 2, table.height_m / 2)
    return box((x1 - x0, y1 - y0, table.height_m), pose, Surface.TABLE)


def floor_mesh(x_range_m: tuple[float, float], y_range_m: tuple[float, float]) -> SceneMesh:
    """The floor z = 0 in tiles, so that tiles behind the camera drop out whole."""
    xs = np.arange(x_range_m[0], x_range_m[1] + 1e-9, FLOOR_TILE_M)
    ys = np.arange(y_range_m[0], y_range_m[1] + 1e-9, FLOOR_TILE_M)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    points = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    index = np.arange(gx.size).reshape(gx.shape)
    a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return SceneMesh.of(points, faces, Surface.FLOOR)


def room_mesh(cell: CellConfig) -> SceneMesh:
    """What stands still in front of the camera: the table and the floor up to below it."""
    camera_x = cell.camera.pose_in_base.xyz[0]
    return SceneMesh.merge(
        [table_mesh(cell.table), floor_mesh((-2.0, camera_x - 0.3), (-2.5, 2.5))]
    )
