"""Clearance checks for the cell: arm against arm, arm against table, arm against itself.

Each pair is tested with a security margin equal to the clearance it must
keep, so one boolean query per configuration answers "is this safe". Pairs
that touch in the home configuration (neighbouring housings, the upper arm's
envelope near its shoulder) are disabled once at load, as MoveIt's setup
assistant does with its "default" collisions; the list is kept so that it can
be shown.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from unfold_towel.arms.model import CellModel

from unfold_towel.errors import ConfigError
from unfold_towel.geometry import JointConfiguration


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
        disabled: list[tuple[str, str]] = []
        keep: list[tuple[int, int, float]] = []
        for k, (i, j, margin) in enumerate(candidates):
            if data.collisionResults[k].isCollision():
                if "left" in (owner[i], owner[j]) and "right" in (owner[i], owner[j]):
                    raise ConfigError(
                        "arms",
                        f"the home configurations collide: "
                        f"{objects[i].name} is within {margin} m of "
                        f"{objects[j].name}",
                    )
                disabled.append((objects[i].name, objects[j].name))
            else:
                keep.append((i, j, margin))
        geometry.removeAllCollisionPairs()
        for i, j, _ in keep:
            geometry.addCollisionPair(pin.CollisionPair(i, j))
        self._geometry = geometry
        self._geometry_data = pin.GeometryData(geometry)
        self._margins = np.array([margin for _, _, margin in keep])
        self._max_margin = float(self._margins.max()) if len(keep) else 0.0
        for k, margin in enumerate(self._margins):
            self._geometry_data.collisionRequests[k].security_margin = float(margin)
            self._geometry_data.collisionRequests[k].enable_contact = False
        self.disabled_pairs: tuple[tuple[str, str], ...] = tuple(disabled)

    @property
    def pair_count(self) -> int:
        return len(self._geometry.collisionPairs)

    def _adjacent(self, joint_a: int, joint_b: int) -> bool:
        parents = self._model.parents
        return bool(parents[joint_a] == joint_b or parents[joint_b] == joint_a)

    def is_clear(self, q: JointConfiguration) -> bool:
        """True when every enabled pair keeps its clearance."""
        return not pin.computeCollisions(
            self._model,
            self._data,
            self._geometry,
            self._geometry_data,
            np.asarray(q, dtype=np.float64),
            True,
        )

    def first_contact(self, q: JointConfiguration) -> Contact | None:
        """The closest pair that breaks its clearance, or None when ``q`` is clear."""
        if self.is_clear(q):
            return None
        pin.computeDistances(
            self._model,
            self._data,
            self._geometry,
            self._geometry_data,
            np.asarray(q, dtype=np.float64),
        )
        distances = np.array([r.min_distance for r in self._geometry_data.distanceResults])
        k = int(np.argmin(distances - self._margins))
        pair = self._geometry.collisionPairs[k]
        objects = self._geometry.geometryObjects
        return Contact(objects[pair.first].name, objects[pair.second].name, float(distances[k]))

    def clearance_slack(self, q: JointConfiguration) -> float:
        """A lower bound on (distance - required clearance) over all pairs; negative only
        when some pair really breaks its clearance.

        Uses the closest pair against the largest clearance, which needs no
        per-pair loop in Python; when that bound is negative, the exact
        per-pair test decides.
        """
        q = np.asarray(q, dtype=np.float64)
        closest = pin.computeDistances(
            self._model, self._data, self._geometry, self._geometry_data, q
        )
        bound = float(self._geometry_data.distanceResults[closest].min_distance - self._max_margin)
        if bound >= 0.0:
            return bound
        return 0.0 if self.is_clear(q) else bound
