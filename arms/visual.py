"""The cell as meshcat draws it: the URDF's visual geometry, placed by forward kinematics.

Everything is drawn under one node per object so that a pose is one transform:
a live view sets those transforms from joint states, an animation keys them
frame by frame. The ghost of a planned motion uses the planner's own collision
capsules, light to send and exactly the volume the collision checks reason about.
Nothing here knows of towels; the preview (tasks/) adds them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import coal
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import ArmName
from unfold_towel.geometry import HomogeneousMatrix, JointConfiguration, pose_from_xyz_rpy

MESH_FORMATS = {".dae": mg.DaeMeshGeometry, ".stl": mg.StlMeshGeometry, ".obj": mg.ObjMeshGeometry}
Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
"""meshcat's cylinders lie along y, coal's along z."""


@dataclass(frozen=True)
class Part:
    """One drawn object: its node name, what to draw, and the fixed offset from its
    geometry placement (a mesh's scale)."""

    name: str
    index: int
    objects: tuple[tuple[str, Any, HomogeneousMatrix], ...]
    """(child name, meshcat geometry, offset) drawn under the part's node."""
    scale: HomogeneousMatrix


class CellVisuals:
    """The cell's meshes (from the composed URDF) and each arm's capsules, ready to draw."""

    def __init__(self, cell: CellModel) -> None:
        self.cell = cell
        self._data = cell.model.createData()
        self.visual = pin.buildGeomFromUrdfString(cell.model, cell.urdf, pin.VISUAL)
        self._visual_data = pin.GeometryData(self.visual)
        self._collision_data = pin.GeometryData(cell.collision_model)
        self.parts = tuple(
            part
            for index, obj in enumerate(self.visual.geometryObjects)
            if (part := _visual_part(index, obj)) is not None
        )

    def load(self, node: Any, colour: int = 0xB8BEC6) -> None:
        """Draw the visual parts under ``node`` (a meshcat visualizer path)."""
        material = mg.MeshPhongMaterial(color=colour)
        for part in self.parts:
            for child, geometry, offset in part.objects:
                node[part.name][child].set_object(geometry, material)
                node[part.name][child].set_transform(offset)

    def poses(self, q: JointConfiguration) -> dict[str, HomogeneousMatrix]:
        """Each visual part's node transform in the base frame at ``q``."""
        pin.forwardKinematics(self.cell.model, self._data, np.asarray(q, dtype=np.float64))
        pin.updateGeometryPlacements(self.cell.model, self._data, self.visual, self._visual_data)
        return {
            part.name: np.asarray(self._visual_data.oMg[part.index].homogeneous) @ part.scale
            for part in self.parts
        }

    def capsule_parts(self, arm: ArmName) -> tuple[Part, ...]:
        """The arm's collision capsules (a cylinder, two end caps) and cylinders, drawable."""
        parts = []
        for index, obj in enumerate(self.cell.collision_model.geometryObjects):
            if self.cell.geometry_owner.get(index) != arm:
                continue
            shape = obj.geometry
            if not isinstance(shape, coal.Capsule | coal.Cylinder):
                continue
            r, half = float(shape.radius), float(shape.halfLength)
            drawn = [("body", mg.Cylinder(2 * half, r), Y_TO_Z)]
            if isinstance(shape, coal.Capsule):
                ends = ((0, 1.0), (1, -1.0))
                drawn += [
                    (f"cap{k}", mg.Sphere(r), pose_from_xyz_rpy((0, 0, s * half), (0, 0, 0)))
                    for k, s in ends
                ]
            parts.append(Part(_node_name(obj.name), index, tuple(drawn), np.eye(4)))
        return tuple(parts)

    def capsule_poses(self, q: JointConfiguration, parts: tuple[Part, ...]) -> dict[str, Any]:
        model, collision = self.cell.model, self.cell.collision_model
        pin.forwardKinematics(model, self._data, np.asarray(q, dtype=np.float64))
        pin.updateGeometryPlacements(model, self._data, collision, self._collision_data)
        return {p.name: np.asarray(self._collision_data.oMg[p.index].homogeneous) for p in parts}


def _visual_part(index: int, obj: pin.GeometryObject) -> Part | None:
    """The meshcat drawing of one URDF visual; None for a shape meshcat cannot draw."""
    shape = obj.geometry
    scale = np.diag([*np.asarray(obj.meshScale, dtype=float), 1.0])
    geometry: Any
    if obj.meshPath and Path(obj.meshPath).suffix.lower() in MESH_FORMATS:
        geometry = MESH_FORMATS[Path(obj.meshPath).suffix.lower()].from_file(obj.meshPath)
    elif isinstance(shape, coal.Box):
        geometry = mg.Box(2 * np.asarray(shape.halfSide))
    elif isinstance(shape, coal.Sphere):
        geometry = mg.Sphere(float(shape.radius))
    elif isinstance(shape, coal.Cylinder):
        return Part(
            _node_name(obj.name),
            index,
            (("body", mg.Cylinder(2 * float(shape.halfLength), float(shape.radius)), Y_TO_Z),),
            scale,
        )
    else:
        return None
    return Part(_node_name(obj.name), index, (("mesh", geometry, np.eye(4)),), scale)


def _node_name(name: str) -> str:
    """meshcat paths split on '/': keep geometry names to one path element."""
    return name.replace("/", "_")
