"""One Pinocchio model of the whole cell, built from its config.

The configuration vector holds both arms' joints (left first, then right, in
the config's order), so a single ``q`` describes the cell and both arms are
checked against each other with the same kinematics that plans them.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import coal
import numpy as np
import numpy.typing as npt
import pinocchio as pin
from unfold_towel.arms.capsules import Capsule, enclosing_capsules
from unfold_towel.arms.cell_urdf import compose_cell_urdf, tcp_frame
from unfold_towel.configs.cell import ArmName, CellConfig
from unfold_towel.errors import ConfigError
from unfold_towel.geometry import FloatArray, HomogeneousMatrix, IntArray, JointConfiguration


@dataclass(frozen=True)
class ArmChain:
    """One arm's slice of the cell model, with the limits the planner respects."""

    name: ArmName
    joint_names: tuple[str, ...]
    q_indices: IntArray
    lower: FloatArray
    upper: FloatArray
    max_velocity: FloatArray
    max_acceleration: FloatArray
    max_jerk: FloatArray
    home: FloatArray
    tcp_frame: str
    pin_joint_ids: frozenset[int]

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    def within_limits(self, q_arm: npt.ArrayLike, tolerance: float = 1e-9) -> bool:
        values = np.asarray(q_arm)
        return bool(
            np.all(values >= self.lower - tolerance) and np.all(values <= self.upper + tolerance)
        )


@dataclass
class CellModel:
    config: CellConfig
    urdf: str
    model: pin.Model
    collision_model: pin.GeometryModel
    arms: dict[ArmName, ArmChain]
    geometry_owner: dict[int, str] = field(default_factory=dict)
    """Geometry object index -> 'left', 'right' or 'world' (table and fixed bases)."""

    @classmethod
    def from_config(cls, config: CellConfig) -> CellModel:
        urdf = compose_cell_urdf(config)
        model = pin.buildModelFromXML(urdf)
        names: tuple[ArmName, ...] = ("left", "right")
        arms = {name: _arm_chain(model, config, name) for name in names}
        order = np.concatenate([arms["left"].q_indices, arms["right"].q_indices])
        if sorted(order.tolist()) != list(range(model.nq)):
            raise ConfigError(
                "arms",
                "the arms' joints must be all of the model's moving joints, "
                "each once; check that the two arms list different joints",
            )
        collision_model = _capsule_geometry(
            model, pin.buildGeomFromUrdfString(model, urdf, pin.COLLISION)
        )
        owner: dict[int, str] = {}
        for index, obj in enumerate(collision_model.geometryObjects):
            owner[index] = next(
                (name for name, arm in arms.items() if obj.parentJoint in arm.pin_joint_ids),
                "world",
            )
        return cls(config, urdf, model, collision_model, arms, owner)

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    def home(self) -> JointConfiguration:
        q = np.zeros(self.nq)
        for arm in self.arms.values():
            q[arm.q_indices] = arm.home
        return q

    def with_arm(
        self, q: JointConfiguration, arm: ArmName, q_arm: npt.ArrayLike
    ) -> JointConfiguration:
        result = np.array(q, dtype=np.float64)
        result[self.arms[arm].q_indices] = np.asarray(q_arm, dtype=np.float64)
        return result

    def frame_pose(self, q: JointConfiguration, frame: str) -> HomogeneousMatrix:
        """``frame_in_base`` at configuration ``q``."""
        if not self.model.existFrame(frame):
            raise KeyError(f"no frame '{frame}' in the cell model")
        data = self.model.createData()
        pin.forwardKinematics(self.model, data, np.asarray(q, dtype=np.float64))
        placement = pin.updateFramePlacement(self.model, data, self.model.getFrameId(frame))
        return np.asarray(placement.homogeneous)

    def tcp_pose(self, q: JointConfiguration, arm: ArmName) -> HomogeneousMatrix:
        return self.frame_pose(q, tcp_frame(arm))

    def arm_distance(self, q: JointConfiguration, points: npt.ArrayLike) -> FloatArray:
        """Each point's distance (m, base frame) to the nearest collision envelope of
        either arm at ``q``, 0 inside one: which points of a depth frame are the robot
        itself. The envelopes hold every link's mesh, so a point they hold may be air
        beside a link, never a link outside them."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        data = self.model.createData()
        geometry = pin.GeometryData(self.collision_model)
        pin.updateGeometryPlacements(
            self.model, data, self.collision_model, geometry, np.asarray(q, dtype=np.float64)
        )
        nearest = np.full(len(p), np.inf)
        for index, obj in enumerate(self.collision_model.geometryObjects):
            if self.geometry_owner[index] == "world":
                continue
            placement = geometry.oMg[index]
            local = (p - placement.translation) @ placement.rotation
            shape = obj.geometry
            if isinstance(shape, coal.Capsule):
                half = np.array([0.0, 0.0, shape.halfLength])
                distance = Capsule(-half, half, shape.radius).distance_to(local)
            elif isinstance(shape, coal.Box):
                outside = np.maximum(np.abs(local) - np.asarray(shape.halfSide), 0.0)
                distance = np.linalg.norm(outside, axis=1)
            else:
                raise TypeError(f"{obj.name}: no distance for a {type(shape).__name__}")
            nearest = np.minimum(nearest, np.maximum(distance, 0.0))
        return nearest


def _arm_chain(model: pin.Model, config: CellConfig, name: ArmName) -> ArmChain:
    arm = config.arms[name]
    q_indices, pin_ids = [], set()
    for joint_name, limits in arm.joints.items():
        key = f"arms.{name}.joints.{joint_name}"
        joint_id = model.getJointId(joint_name)
        if joint_id >= model.njoints:
            raise ConfigError(key, "joint not found in the composed cell model")
        if model.nqs[joint_id] != 1:
            raise ConfigError(key, "only revolute and prismatic joints can be driven")
        index = model.idx_qs[joint_id]
        low, high = limits.position
        urdf_low, urdf_high = model.lowerPositionLimit[index], model.upperPositionLimit[index]
        if low < urdf_low - 1e-6 or high > urdf_high + 1e-6:
            raise ConfigError(
                f"{key}.position",
                f"[{low}, {high}] exceeds the URDF's limits [{urdf_low:.5f}, {urdf_high:.5f}]",
            )
        urdf_velocity = model.velocityLimit[index]
        if urdf_velocity > 0 and limits.velocity > urdf_velocity + 1e-9:
            raise ConfigError(
                f"{key}.velocity",
                f"{limits.velocity} exceeds the URDF's velocity limit {urdf_velocity}",
            )
        q_indices.append(index)
        pin_ids.add(joint_id)
    flange = model.getFrameId(arm.flange_link)
    chain_ids = set()
    joint = model.frames[flange].parentJoint
    while joint > 0:
        chain_ids.add(joint)
        joint = model.parents[joint]
    if chain_ids != pin_ids:
        raise ConfigError(
            f"arms.{name}.joints",
            "must be exactly the moving joints from "
            f"{arm.base_link} to {arm.flange_link}: "
            f"{', '.join(model.names[j] for j in sorted(chain_ids))}",
        )
    joints = list(arm.joints.values())
    return ArmChain(
        name=name,
        joint_names=tuple(arm.joints),
        q_indices=np.asarray(q_indices, dtype=np.int64),
        lower=np.array([j.position[0] for j in joints]),
        upper=np.array([j.position[1] for j in joints]),
        max_velocity=np.array([j.velocity for j in joints]),
        max_acceleration=np.array([j.acceleration for j in joints]),
        max_jerk=np.array([j.jerk for j in joints]),
        home=np.asarray(arm.home, dtype=np.float64),
        tcp_frame=tcp_frame(name),
        pin_joint_ids=frozenset(pin_ids),
    )


def _capsule_geometry(model: pin.Model, meshes: pin.GeometryModel) -> pin.GeometryModel:
    """Meshes replaced by their enclosing capsules; primitives (boxes) kept as they are."""
    result = pin.GeometryModel()
    for obj in meshes.geometryObjects:
        name = obj.name.removesuffix("_0")
        geometry = obj.geometry
        if not isinstance(geometry, coal.BVHModelBase):
            _add(result, name, obj, geometry, obj.placement)
            continue
        vertices = np.asarray(geometry.vertices())
        triangles = np.array(
            [[geometry.tri_indices(i)[k] for k in range(3)] for i in range(geometry.num_tris)]
        )
        for index, capsule in enumerate(enclosing_capsules(vertices, triangles)):
            axis = capsule.end - capsule.start
            direction = axis / np.linalg.norm(axis) if capsule.length > 1e-9 else np.eye(3)[2]
            rotation = pin.Quaternion.FromTwoVectors(np.eye(3)[2], direction).matrix()
            centre = (capsule.start + capsule.end) / 2
            _add(
                result,
                name if index == 0 else f"{name}_{index}",
                obj,
                coal.Capsule(capsule.radius, capsule.length),
                obj.placement * pin.SE3(rotation, centre),
            )
    return result


def _add(
    result: pin.GeometryModel,
    name: str,
    source: pin.GeometryObject,
    geometry: coal.CollisionGeometry,
    placement: pin.SE3,
) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # pinocchio's deprecated-overload notice
        copy = pin.GeometryObject(name, source.parentFrame, source.parentJoint, geometry, placement)
    result.addGeometryObject(copy)
