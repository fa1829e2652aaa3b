"""Clearance checks for the cell: arm against arm, arm against table, arm against itself.

Each pair is tested with a security margin equal to the clearance it must
keep, so one boolean query per configuration answers "is this safe". A pair
already closer than its clearance in the home configuration (a shoulder
housing just above the table) is checked for contact only; a pair whose
envelopes overlap at home (neighbouring housings of one arm) is disabled, as
MoveIt's setup assistant does with its "default" collisions. Both lists are
kept so that they can be shown.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import ArmName
from unfold_towel.errors import ConfigError
from unfold_towel.geometry import FloatArray, JointConfiguration


@dataclass(frozen=True)
class Contact:
    first: str
    second: str
    distance_m: float
    """Distance between the two envelopes; below the pair's clearance, possibly negative."""


class CollisionChecker:
    def __init__(self, cell: CellModel) -> None:
        self._cell = cell
        self._model = cell.model
        self._data = cell.model.createData()
        geometry = cell.collision_model.copy()
        planning = cell.config.planning
        objects = geometry.geometryObjects
        owner = cell.geometry_owner
        candidates: list[tuple[int, int, float]] = []
        for i in range(len(objects)):
            for j in range(i + 1, len(objects)):
                a, b = objects[i], objects[j]
                if a.parentJoint == b.parentJoint or self._adjacent(a.parentJoint, b.parentJoint):
                    continue
                kinds = {owner[i], owner[j]}
                if kinds == {"world"}:
                    continue
                if len(kinds) == 1:
                    margin = planning.min_self_distance_m
                elif "world" in kinds:
                    margin = planning.min_table_distance_m
                else:
                    margin = planning.min_arm_distance_m
                candidates.append((i, j, margin))
        for i, j, _ in candidates:
            geometry.addCollisionPair(pin.CollisionPair(i, j))
        data = pin.GeometryData(geometry)
        for k, (_, _, margin) in enumerate(candidates):
            data.collisionRequests[k].security_margin = margin
            data.collisionRequests[k].enable_contact = False
        home = cell.home()
        pin.computeCollisions(self._model, self._data, geometry, data, home, False)
        touching = [data.collisionResults[k].isCollision() for k in range(len(candidates))]
        for request in data.collisionRequests:
            request.security_margin = 0.0
        pin.computeCollisions(self._model, self._data, geometry, data, home, False)
        disabled: list[tuple[str, str]] = []
        reduced: list[tuple[str, str]] = []
        keep: list[tuple[int, int, float]] = []
        for k, (i, j, margin) in enumerate(candidates):
            pair = (objects[i].name, objects[j].name)
            if not touching[k]:
                keep.append((i, j, margin))
                continue
            if "left" in (owner[i], owner[j]) and "right" in (owner[i], owner[j]):
                raise ConfigError(
                    "arms",
                    f"the home configurations collide: {pair[0]} is within {margin} m of {pair[1]}",
                )
            if data.collisionResults[k].isCollision():
                disabled.append(pair)  # overlapping envelopes of neighbouring housings
            else:
                reduced.append(pair)  # closer than its clearance at home: forbid contact only
                keep.append((i, j, 0.0))
        self._all = _PairSet(cell, geometry, keep)
        self.disabled_pairs: tuple[tuple[str, str], ...] = tuple(disabled)
        self.contact_only_pairs: tuple[tuple[str, str], ...] = tuple(reduced)
        self._swept = {name: self._swept_sets(geometry, keep, name) for name in cell.arms}

    def _swept_sets(
        self, geometry: pin.GeometryModel, keep: list[tuple[int, int, float]], arm: ArmName
    ) -> list[tuple[FloatArray, _PairSet]]:
        """The pairs a move of ``arm`` can change, in groups that share a clearance, the
        link whose envelope moves and the first joint that moves it against the other side
        (the pan joint moves the wrist against the table; only the wrist joints move the
        gripper against the forearm). Each group comes with its reach: for each of the
        arm's joints, how far the envelopes that joint moves, in that group, travel per
        radian at most. Envelopes near the base move little and are tested rarely.
        """
        chain = self._cell.arms[arm]
        model = self._cell.model
        objects = geometry.geometryObjects
        joint_ids = [model.getJointId(name) for name in chain.joint_names]
        groups: dict[tuple[int, int, float], tuple[list[tuple[int, int, float]], FloatArray]] = {}
        for i, j, margin in keep:
            sides = [_ancestors(model, objects[k].parentJoint) & set(joint_ids) for k in (i, j)]
            moving = sides[0] ^ sides[1]  # the joints on one side's chain only
            if not moving:
                continue
            mover = i if moving <= sides[0] else j
            reach = _object_reach(self._cell, joint_ids, objects[mover])
            reach[[joint not in moving for joint in joint_ids]] = 0.0
            key = (objects[mover].parentJoint, min(moving), margin)
            pairs, group_reach = groups.setdefault(key, ([], np.zeros(len(joint_ids))))
            pairs.append((i, j, margin))
            np.maximum(group_reach, reach, out=group_reach)
        return [
            (group_reach, _PairSet(self._cell, geometry, pairs))
            for pairs, group_reach in groups.values()
        ]

    @property
    def pair_count(self) -> int:
        return self._all.size

    def _adjacent(self, joint_a: int, joint_b: int) -> bool:
        parents = self._model.parents
        return bool(parents[joint_a] == joint_b or parents[joint_b] == joint_a)

    def is_clear(self, q: JointConfiguration) -> bool:
        """True when every enabled pair keeps its clearance."""
        return self._all.is_clear(np.asarray(q, dtype=np.float64))

    def clearance_slacks(self, q: JointConfiguration) -> FloatArray:
        """Per enabled pair, its distance less its clearance (negative: too close)."""
        return self._all.slacks(np.asarray(q, dtype=np.float64))

    def first_contact(self, q: JointConfiguration) -> Contact | None:
        """The pair that most breaks its clearance, or None when ``q`` is clear."""
        return self._all.worst_contact(np.asarray(q, dtype=np.float64))

    def first_break_on_line(
        self,
        arm: ArmName,
        q_cell: JointConfiguration,
        start: FloatArray,
        goal: FloatArray,
        step_m: float,
    ) -> float | None:
        """Where (fraction in [0, 1]) ``arm`` moving on the joint-space line from ``start``
        to ``goal`` first breaks a clearance, or None.

        Conservative advancement: rotating joint ``k`` by ``dq`` moves no point
        of a group's envelopes more than ``reach[k] * |dq|``, so a group of
        pairs whose closest pair is ``d`` apart against clearance ``c`` cannot
        come closer than ``c - step_m / 2`` before the arm has gone a further
        ``(d - c + step_m / 2) / sweep`` of the line, ``sweep`` summing only
        the joints that move that group's pairs against each other. Each group
        is tested again only then: often where it is tight, rarely where it is
        far from everything.
        """
        chain = self._cell.arms[arm]
        delta = np.asarray(goal, dtype=np.float64) - np.asarray(start, dtype=np.float64)
        groups = self._swept[arm]
        sweeps = [float(np.abs(delta) @ reach) for reach, _ in groups]
        due = [0.0] * len(groups)  # groups the move cannot change are tested once, at 0
        q = np.array(q_cell, dtype=np.float64)
        model, data = self._model, self._data
        s = 0.0
        while True:
            q[chain.q_indices] = start + s * delta
            pin.forwardKinematics(model, data, q)
            for index, (_, pairs) in enumerate(groups):
                if due[index] > s + 1e-12:
                    continue
                slack = pairs.closest_slack(data)
                if slack < 0.0:
                    return s
                sweep = sweeps[index]
                due[index] = s + (slack + step_m / 2) / sweep if sweep > 0.0 else np.inf
            if s >= 1.0:
                return None
            s = min(1.0, min(due))


class _PairSet:
    """Some collision pairs of the cell, in a geometry model holding only their envelopes,
    so that placing them after forward kinematics costs only what they need.
    """

    def __init__(
        self, cell: CellModel, geometry: pin.GeometryModel, pairs: list[tuple[int, int, float]]
    ) -> None:
        self._model = cell.model
        self._data = cell.model.createData()
        used = sorted({index for i, j, _ in pairs for index in (i, j)})
        local = {index: position for position, index in enumerate(used)}
        self._geometry = pin.GeometryModel()
        for index in used:
            self._geometry.addGeometryObject(geometry.geometryObjects[index])
        for i, j, _ in pairs:
            self._geometry.addCollisionPair(pin.CollisionPair(local[i], local[j]))
        self._geometry_data = pin.GeometryData(self._geometry)
        self._margins = np.array([margin for _, _, margin in pairs])
        for k, margin in enumerate(self._margins):
            self._geometry_data.collisionRequests[k].security_margin = float(margin)
            self._geometry_data.collisionRequests[k].enable_contact = False
        self.size = len(pairs)
        self._max_margin = float(self._margins.max()) if pairs else 0.0

    def is_clear(self, q: FloatArray) -> bool:
        if self.size == 0:
            return True
        return not pin.computeCollisions(
            self._model, self._data, self._geometry, self._geometry_data, q, True
        )

    def closest_slack(self, data: pin.Data) -> float:
        """A lower bound on (distance - clearance) over the set at the joint placements of
        ``data`` (forward kinematics already done): the closest pair's distance less the
        largest clearance, exact when the pairs share one.
        """
        if self.size == 0:
            return np.inf
        pin.updateGeometryPlacements(self._model, data, self._geometry, self._geometry_data)
        closest = pin.computeDistances(self._geometry, self._geometry_data)
        distance = self._geometry_data.distanceResults[closest].min_distance
        return float(distance - self._max_margin)

    def slacks(self, q: FloatArray) -> FloatArray:
        pin.computeDistances(self._model, self._data, self._geometry, self._geometry_data, q)
        distances = np.array([r.min_distance for r in self._geometry_data.distanceResults])
        result: FloatArray = distances - self._margins
        return result

    def worst_contact(self, q: FloatArray) -> Contact | None:
        if self.is_clear(q):
            return None
        slacks = self.slacks(q)
        k = int(np.argmin(slacks))
        pair = self._geometry.collisionPairs[k]
        objects = self._geometry.geometryObjects
        distance = float(slacks[k] + self._margins[k])
        return Contact(objects[pair.first].name, objects[pair.second].name, distance)


def _object_reach(cell: CellModel, joint_ids: list[int], obj: pin.GeometryObject) -> FloatArray:
    """For each joint of an arm, a bound on how far ``obj``'s envelope moves per radian of
    that joint (zero for joints that do not carry it).

    A capsule is the set of points within its radius of a segment (a sphere,
    of its centre), so moving the segment's ends by at most ``d`` moves the
    whole envelope by at most ``d``: only those points count, not the radius.
    Other shapes are bounded by the corners of their bounding box. About its
    own joint's axis these points move by their distance from that axis;
    about joints further back, by at most their distance from the joint's
    origin, bounded through the link offsets.
    """
    reach = np.zeros(len(joint_ids))
    if obj.parentJoint not in joint_ids:
        return reach
    model = cell.model
    geometry = obj.geometry
    if isinstance(geometry, coal.Capsule):
        local = np.array([[0.0, 0.0, -geometry.halfLength], [0.0, 0.0, geometry.halfLength]])
    elif isinstance(geometry, coal.Sphere):
        local = np.zeros((1, 3))
    else:
        # Any other shape lies in its bounding box; a point's distance from an axis or
        # an origin is convex, so the box's corners bound it for every point inside.
        geometry.computeLocalAABB()
        box = geometry.aabb_local
        local = np.array(list(itertools.product(*zip(box.min_, box.max_, strict=True))))
    points = local @ obj.placement.rotation.T + obj.placement.translation  # parent joint frame
    own = joint_ids.index(obj.parentJoint)
    axis = _revolute_axis(model, obj.parentJoint)
    if axis is None:
        reach[own] = float(np.max(np.linalg.norm(points, axis=1)))
    else:
        radial = points - np.outer(points @ axis, axis)
        reach[own] = float(np.max(np.linalg.norm(radial, axis=1)))
    extent = float(np.max(np.linalg.norm(points, axis=1)))
    for index in range(own - 1, -1, -1):
        extent += float(np.linalg.norm(model.jointPlacements[joint_ids[index + 1]].translation))
        reach[index] = extent
    return reach


def _revolute_axis(model: pin.Model, joint: int) -> FloatArray | None:
    """The unit axis of an axis-aligned revolute joint in its own frame, or None."""
    name = model.joints[joint].shortname()
    for suffix, axis in (("RX", 0), ("RY", 1), ("RZ", 2)):
        if name.endswith(suffix):
            unit: FloatArray = np.eye(3)[axis]
            return unit
    return None


def _ancestors(model: pin.Model, joint: int) -> set[int]:
    """The joint and every joint between it and the universe."""
    chain = set()
    while joint > 0:
        chain.add(joint)
        joint = model.parents[joint]
    return chain
