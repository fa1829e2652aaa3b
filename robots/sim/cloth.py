"""MuJoCo flex cloth held by mocap grippers.

The towel is a 2D flex grid: edge-length equality constraints keep it from
stretching, shell bending elasticity gives it terry cloth's drape, and flex
self-collision keeps layers from passing through each other. Each gripper is
a mocap body; closing it activates connect equalities to the cloth vertices
between its fingers (anchored where they are, squeezed onto the finger plane),
opening deactivates them. Of each sheet between the fingers, only the vertex
nearest the TCP is held firmly, the others compliantly: the grid is coarser than
a pad (CAUGHT_SOLREF). Every gripper/vertex equality exists from compile time,
inactive, because activating a constraint is cheap and recompiling is not.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt
from unfold_towel.geometry import FloatArray, HomogeneousMatrix, invert_pose, transform_points
from unfold_towel.robots.sim.towel import TowelSpec

TIMESTEP_S = 0.004
"""Explicit bending at a held corner flutters at 5 ms; 4 ms is stable and still cheap."""
GRIPPER_SOLREF = (0.005, 1.0)
GRIPPER_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
CAUGHT_SOLREF = (0.2, 1.0)
"""For the vertices a gripper catches beyond the one nearest its TCP on the same sheet.
A pad 12 mm across holds a point of the cloth, which bends sharply at the pad's edge;
the 2.5 cm grid cannot bend there, so holding every caught vertex firmly clamped a
5 cm patch in its grasped orientation and skewed a towel spread between two corners.
Held this softly they yield to the cloth's weight, as cloth at a pad's edge does, and
still carry a wrist's turn to the towel, as pad friction does; much softer (1 s) and a
half turn of the wrist barely turns the towel. Both are tests (tests/robots/sim)."""
SETTLE_DRAG_TIME_S = 0.3
"""Time constant of the still-air drag applied to each vertex; it damps the
pendulum swing of a hanging towel without changing where it comes to rest."""
FINGER_ZONE_PINCH_RADII = 3.0
"""Cloth this many pinch radii from a closing gripper's TCP counts as in its fingers."""
SQUEEZE = 0.1
"""Fraction of its distance from the finger plane a pinched vertex keeps."""


@dataclass(frozen=True)
class SettleResult:
    settled: bool
    sim_s: float
    wall_s: float
    kinetic_energy_j_per_kg: float


class ClothWorld:
    """One towel and named grippers; poses in the cell's base frame."""

    def __init__(
        self,
        towel: TowelSpec,
        gripper_names: Sequence[str],
        pinch_radius_m: float,
        closing_axis_in_tcp: Sequence[float] = (0.0, 1.0, 0.0),
    ) -> None:
        self.towel = towel
        self.gripper_names = tuple(gripper_names)
        nu, nv = towel.grid_counts
        self._spacing = (towel.width_m / (nu - 1), towel.height_m / (nv - 1))
        self.pinch_radius_m = max(pinch_radius_m, 1.05 * max(self._spacing))
        self._closing_axis = np.asarray(closing_axis_in_tcp, dtype=np.float64)
        spec = mujoco.MjSpec.from_string(self._xml())
        spec.compile()  # expands the flexcomp so that its vertex bodies have names
        for name in self.gripper_names:
            for k in range(nu * nv):
                eq = spec.add_equality()
                eq.type = mujoco.mjtEq.mjEQ_CONNECT
                eq.objtype = mujoco.mjtObj.mjOBJ_BODY
                eq.name1 = _mocap_name(name)
                eq.name2 = f"towel_{k}"
                eq.active = False
                eq.solref = list(GRIPPER_SOLREF)
                eq.solimp = list(GRIPPER_SOLIMP)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._vertex_body = self.model.flex_vertbodyid.copy()
        self._rest = self.model.body_pos[self._vertex_body].copy()
        self._vertex_mass = float(self.model.body_mass[self._vertex_body[0]])
        first_connect = int(np.flatnonzero(self.model.eq_type == mujoco.mjtEq.mjEQ_CONNECT)[0])
        self._eq_base = {
            name: first_connect + g * nu * nv for g, name in enumerate(self.gripper_names)
        }
        self._mocap = {
            name: int(self.model.body_mocapid[self.model.body(_mocap_name(name)).id])
            for name in self.gripper_names
        }
        self.model.dof_damping[:] = self._vertex_mass / SETTLE_DRAG_TIME_S
        self.grid_uv = towel.grid_uv()
        self.faces = towel.grid_faces()
        self._neighbours: list[set[int]] = [set() for _ in range(nu * nv)]
        for a, b in np.concatenate(
            [self.faces[:, [0, 1]], self.faces[:, [1, 2]], self.faces[:, [2, 0]]]
        ):
            self._neighbours[int(a)].add(int(b))
            self._neighbours[int(b)].add(int(a))
        mujoco.mj_forward(self.model, self.data)

    def _xml(self) -> str:
        t = self.towel
        nu, nv = t.grid_counts
        su, sv = self._spacing
        return f"""
<mujoco model="towel">
  <option timestep="{TIMESTEP_S}" integrator="Euler" solver="Newton" iterations="50"
          tolerance="1e-6" jacobian="sparse"/>
  <size memory="256M"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    {"".join(f'<body name="{_mocap_name(n)}" mocap="true"/>' for n in self.gripper_names)}
    <flexcomp name="towel" type="grid" dim="2" count="{nu} {nv} 1" spacing="{su} {sv} 1"
              mass="{t.mass_kg}" radius="0.003">
      <contact selfcollide="auto" condim="3" solref="0.01 1" friction="0.6"/>
      <edge equality="true" damping="0.02" solref="{2 * TIMESTEP_S} 1" solimp="0.99 0.999 0.001"/>
      <elasticity young="{t.young_pa}" poisson="{t.poisson}" thickness="{t.thickness_m}"
                  damping="0.002" elastic2d="bend"/>
    </flexcomp>
  </worldbody>
</mujoco>"""

    # --- state -----------------------------------------------------------------

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    @property
    def vertex_count(self) -> int:
        return len(self._vertex_body)

    def vertices(self) -> FloatArray:
        """(n, 3) vertex positions in the base frame."""
        return np.array(self.data.flexvert_xpos, dtype=np.float64)

    def set_vertices(self, positions: FloatArray, velocities: FloatArray | None = None) -> None:
        self.data.qpos[:] = (positions - self._rest).ravel()
        self.data.qvel[:] = 0.0 if velocities is None else velocities.ravel()
        mujoco.mj_forward(self.model, self.data)

    def kinetic_energy_j_per_kg(self) -> float:
        """Specific kinetic energy of the cloth outside the closed grippers' finger zones.

        Cloth squeezed between fingers bends sharply, and there the explicit
        bending forces chatter at a few centimetres per second without moving
        the towel; the camera cannot see it under the fingers either.
        """
        speed_sq = np.sum(self.data.qvel.reshape(-1, 3) ** 2, axis=1)
        free = np.ones(len(speed_sq), dtype=bool)
        points = self.vertices()
        for name in self.gripper_names:
            if len(self.pinched(name)):
                tcp = self.data.mocap_pos[self._mocap[name]]
                free &= (
                    np.linalg.norm(points - tcp, axis=1)
                    > FINGER_ZONE_PINCH_RADII * self.pinch_radius_m
                )
        return float(0.5 * np.mean(speed_sq[free])) if free.any() else 0.0

    def gripper_pose(self, name: str) -> HomogeneousMatrix:
        mocap = self._mocap[name]
        pose = np.eye(4)
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, self.data.mocap_quat[mocap])
        pose[:3, :3] = rotation.reshape(3, 3)
        pose[:3, 3] = self.data.mocap_pos[mocap]
        return pose

    def set_gripper_pose(self, name: str, tcp_in_base: HomogeneousMatrix) -> None:
        mocap = self._mocap[name]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(tcp_in_base[:3, :3]).ravel())
        self.data.mocap_pos[mocap] = tcp_in_base[:3, 3]
        self.data.mocap_quat[mocap] = quat

    def load(self, name: str) -> tuple[FloatArray, FloatArray]:
        """Force (N) and torque about the TCP (N m) that the cloth exerts on gripper
        ``name``, in the base frame: the forces of its active connect equalities, one
        world-frame row per axis, as the last step solved them."""
        data = self.data
        n = data.nefc
        base = self._eq_base[name]
        rows = np.flatnonzero(
            (data.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
            & (data.efc_id[:n] >= base)
            & (data.efc_id[:n] < base + self.vertex_count)
        )
        if not len(rows):
            return np.zeros(3), np.zeros(3)
        forces = np.asarray(data.efc_force[rows], dtype=np.float64).reshape(-1, 3)
        vertices = self.vertices()[np.asarray(data.efc_id[rows[::3]]) - base]
        arms = vertices - self.gripper_pose(name)[:3, 3]
        return forces.sum(axis=0), np.cross(arms, forces).sum(axis=0)

    def pinched(self, name: str) -> npt.NDArray[np.int64]:
        """Indices of the vertices gripper ``name`` holds."""
        base = self._eq_base[name]
        return np.flatnonzero(self.data.eq_active[base : base + self.vertex_count])

    # --- grippers --------------------------------------------------------------

    def close(self, name: str) -> int:
        """Pinch every vertex within the pinch radius of the TCP; returns how many."""
        tcp = self.gripper_pose(name)
        points = self.vertices()
        near = np.flatnonzero(np.linalg.norm(points - tcp[:3, 3], axis=1) <= self.pinch_radius_m)
        self.attach(name, near)
        return len(near)

    def attach(
        self, name: str, vertices: npt.ArrayLike, anchors_in_tcp: FloatArray | None = None
    ) -> None:
        """Hold ``vertices`` at ``anchors_in_tcp`` (default: where they are, squeezed)."""
        index = np.asarray(vertices, dtype=np.int64)
        if anchors_in_tcp is None:
            local = transform_points(invert_pose(self.gripper_pose(name)), self.vertices()[index])
            along = local @ self._closing_axis
            anchors_in_tcp = local - np.outer((1.0 - SQUEEZE) * along, self._closing_axis)
        eq = self._eq_base[name] + index
        self.model.eq_data[eq, 0:3] = anchors_in_tcp
        self.model.eq_data[eq, 3:6] = 0.0
        self.model.eq_solref[eq] = CAUGHT_SOLREF
        self.model.eq_solref[eq[self._pad_points(index, anchors_in_tcp)]] = GRIPPER_SOLREF
        self.data.eq_active[eq] = 1

    def sheets(self, vertices: npt.ArrayLike) -> list[npt.NDArray[np.int64]]:
        """``vertices`` split into the sets joined through the grid among themselves: a fold
        or a layer behind caught with a corner is a sheet of its own."""
        unseen = {int(k) for k in np.asarray(vertices, dtype=np.int64)}
        out = []
        while unseen:
            sheet, frontier = set(), [unseen.pop()]
            while frontier:
                k = frontier.pop()
                sheet.add(k)
                joined = self._neighbours[k] & unseen
                unseen -= joined
                frontier.extend(joined)
            out.append(np.array(sorted(sheet), dtype=np.int64))
        return out

    def _pad_points(self, index: npt.NDArray[np.int64], anchors: FloatArray) -> list[int]:
        """Positions in ``index`` of the vertex nearest the TCP on each sheet: held firmly,
        the rest of the sheet softly (CAUGHT_SOLREF)."""
        position = {int(k): i for i, k in enumerate(index)}
        distance = np.linalg.norm(anchors, axis=1)
        return [
            min((position[int(k)] for k in sheet), key=lambda i: distance[i])
            for sheet in self.sheets(index)
        ]

    def open(self, name: str) -> None:
        base = self._eq_base[name]
        self.data.eq_active[base : base + self.vertex_count] = 0

    # --- time ------------------------------------------------------------------

    def step(self, duration_s: float) -> None:
        for _ in range(max(1, round(duration_s / TIMESTEP_S))):
            mujoco.mj_step(self.model, self.data)

    def settle(
        self, max_s: float = 12.0, threshold_j_per_kg: float = 1.25e-5, min_s: float = 0.3
    ) -> SettleResult:
        """Step until the specific kinetic energy stays below ``threshold`` (rms 5 mm/s)."""
        start_wall, start_sim = time.perf_counter(), self.time_s
        check = max(1, round(0.05 / TIMESTEP_S))
        steps = 0
        energy = self.kinetic_energy_j_per_kg()
        while self.time_s - start_sim < max_s:
            mujoco.mj_step(self.model, self.data)
            steps += 1
            if steps % check == 0:
                energy = self.kinetic_energy_j_per_kg()
                if not np.isfinite(energy):
                    raise FloatingPointError("the cloth simulation diverged")
                if energy < threshold_j_per_kg and self.time_s - start_sim >= min_s:
                    break
        return SettleResult(
            settled=energy < threshold_j_per_kg,
            sim_s=self.time_s - start_sim,
            wall_s=time.perf_counter() - start_wall,
            kinetic_energy_j_per_kg=energy,
        )

    def rotate_about_vertical(self, pivot: FloatArray, angle_rad: float) -> None:
        """Turn the whole scene rigidly about the vertical through ``pivot``.

        A slow wrist turn of a hanging towel ends in the same equilibrium
        rotated, so this stands in for it without simulating the turn.
        """
        c, s = np.cos(angle_rad), np.sin(angle_rad)
        turn = np.eye(4)
        turn[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        turn[:3, 3] = pivot - turn[:3, :3] @ pivot
        velocities = self.data.qvel.reshape(-1, 3) @ turn[:3, :3].T
        self.set_vertices(transform_points(turn, self.vertices()), velocities)
        for name in self.gripper_names:
            self.set_gripper_pose(name, turn @ self.gripper_pose(name))
        mujoco.mj_forward(self.model, self.data)


def _mocap_name(gripper: str) -> str:
    return f"gripper_{gripper}"
