"""Seeded towels hanging from one corner in gripper A, as a real cell receives them.

Three ways a towel arrives: a clean corner hang; a corner with some more cloth
from one of its sides pinched in the same gripper, so that folds start at the
grasp point (the seed paper's case); and a pinch deeper into the towel whose
cloth is pushed behind, leaving a flap hanging at the back. After settling,
the gripper turns the towel about the vertical so that its broad side faces
the camera, as a cell's wrist would.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from enum import Enum

import numpy as np
from unfold_towel.geometry import FloatArray, HomogeneousMatrix, invert_pose, transform_points
from unfold_towel.robots.sim.cloth import SQUEEZE, ClothWorld
from unfold_towel.robots.sim.towel import Corner

PINCH_RAMP_S = 0.8
PINCHED_LAYER_OFFSET_M = 0.008
"""Between two pinched layers: more than twice the flex contact radius (3 mm)."""


class HangStyle(Enum):
    CLEAN = "clean"
    PINCHED_FOLD = "pinched_fold"
    FLAP_BEHIND = "flap_behind"
    RANDOM_POINT = "random_point"
    """Held at a point that is no corner: where a cell's task starts before it has one."""

    @classmethod
    def random(cls, rng: np.random.Generator) -> HangStyle:
        return [cls.CLEAN, cls.PINCHED_FOLD, cls.FLAP_BEHIND][int(rng.choice(3, p=[0.3, 0.5, 0.2]))]


@dataclass(frozen=True)
class Hanging:
    """How a simulated towel came to hang: for judging and for reports, never for the pipeline."""

    held: Corner
    style: HangStyle
    extra_pinch_ab: tuple[float, float] | None
    """Towel coordinates of the extra cloth pinched with the corner."""
    turn_rad: float
    sim_s: float
    wall_s: float
    settled: bool


def hang_towel(
    world: ClothWorld,
    gripper: str,
    tcp_in_base: HomogeneousMatrix,
    camera_in_base: HomogeneousMatrix,
    rng: np.random.Generator,
    style: HangStyle,
    held: Corner | None = None,
) -> Hanging:
    """Put the towel in ``gripper`` at ``tcp_in_base`` and let it come to rest."""
    towel = world.towel
    held = Corner(int(rng.integers(4))) if held is None else held
    ab = towel.towel_coordinates(world.grid_uv, held)
    tcp = tcp_in_base[:3, 3]
    facing = _horizontal(camera_in_base[:3, 3] - tcp)
    across = np.array([-facing[1], facing[0], 0.0]) * (1.0 if rng.random() < 0.5 else -1.0)
    diagonal = np.array([towel.width_m, towel.height_m]) / np.hypot(towel.width_m, towel.height_m)
    down = ab @ diagonal
    side = ab @ np.array([-diagonal[1], diagonal[0]])
    phase = rng.uniform(0, 2 * np.pi, size=2)
    ripple = 0.01 * np.sin(7.0 * ab[:, 0] + phase[0]) * np.cos(5.0 * ab[:, 1] + phase[1])
    start = (
        tcp + np.outer(side, across) - np.outer(down, [0.0, 0.0, 1.0]) + np.outer(ripple, facing)
    )
    world.set_gripper_pose(gripper, tcp_in_base)
    world.set_vertices(start)
    world.attach(gripper, np.flatnonzero(np.linalg.norm(ab, axis=1) <= world.pinch_radius_m))

    sim_s = wall_s = 0.0
    extra: tuple[float, float] | None = None
    if style is not HangStyle.CLEAN:
        extra = _extra_pinch_point(towel.width_m, towel.height_m, style, rng)
        behind = style is HangStyle.FLAP_BEHIND
        sim_s, wall_s = _pinch_into(
            world, gripper, ab, np.array(extra), -facing if behind else facing
        )
    settle = world.settle()
    turn = _turn_to_face(world, tcp, camera_in_base[:3, 3])
    world.rotate_about_vertical(tcp, turn)
    return Hanging(
        held=held,
        style=style,
        extra_pinch_ab=extra,
        turn_rad=turn,
        sim_s=sim_s + settle.sim_s,
        wall_s=wall_s + settle.wall_s,
        settled=settle.settled,
    )


def hang_from_point(
    world: ClothWorld,
    gripper: str,
    tcp_in_base: HomogeneousMatrix,
    camera_in_base: HomogeneousMatrix,
    rng: np.random.Generator,
) -> Hanging:
    """Put the towel in ``gripper`` by a random point at least a fifth of each side in from
    the outline, dropped from a flat sheet turned at random in its plane, and let it rest."""
    towel = world.towel
    point = np.array(
        [rng.uniform(0.2, 0.8) * towel.width_m, rng.uniform(0.2, 0.8) * towel.height_m]
    )
    uv = world.grid_uv
    tcp = tcp_in_base[:3, 3]
    facing = _horizontal(camera_in_base[:3, 3] - tcp)
    across = np.array([-facing[1], facing[0], 0.0])
    angle = rng.uniform(0.0, 2.0 * np.pi)
    c, s = np.cos(angle), np.sin(angle)
    local = (uv - point) @ np.array([[c, -s], [s, c]]).T
    # The sheet leans away from the camera above the gripper, so what falls, falls behind.
    start = tcp + np.outer(local[:, 0], across) + np.outer(local[:, 1], [0.0, 0.0, 1.0])
    start -= np.outer(np.maximum(local[:, 1], 0.0) * 0.3, facing)
    world.set_gripper_pose(gripper, tcp_in_base)
    world.set_vertices(start)
    held = np.flatnonzero(np.linalg.norm(uv - point, axis=1) <= world.pinch_radius_m)
    world.attach(gripper, held)
    settle = world.settle(max_s=20.0)
    turn = _turn_to_face(world, tcp, camera_in_base[:3, 3])
    world.rotate_about_vertical(tcp, turn)
    return Hanging(
        held=Corner.U0_V0,
        style=HangStyle.RANDOM_POINT,
        extra_pinch_ab=(float(point[0]), float(point[1])),
        turn_rad=turn,
        sim_s=settle.sim_s,
        wall_s=settle.wall_s,
        settled=settle.settled,
    )


def _extra_pinch_point(
    width: float, height: float, style: HangStyle, rng: np.random.Generator
) -> tuple[float, float]:
    """A point on a side next to the held corner (a fold from the grasp point), or deeper in."""
    along_width = rng.random() < 0.5
    length = width if along_width else height
    if style is HangStyle.PINCHED_FOLD:
        distance = rng.uniform(0.15, 0.5) * length
        inward = rng.uniform(0.0, 0.05)
    else:
        distance = rng.uniform(0.35, 0.7) * length
        inward = rng.uniform(0.1, 0.3) * (height if along_width else width)
    return (distance, inward) if along_width else (inward, distance)


def _pinch_into(
    world: ClothWorld, gripper: str, ab: FloatArray, point_ab: FloatArray, push: FloatArray
) -> tuple[float, float]:
    """Draw the cloth at ``point_ab`` into the gripper, passing on the ``push`` side of it.

    Returns the simulated and wall seconds it took.
    """
    near = np.linalg.norm(ab - point_ab, axis=1) <= world.pinch_radius_m
    near &= ~np.isin(np.arange(len(ab)), world.pinched(gripper))
    index = np.flatnonzero(near)
    tcp_in_base = world.gripper_pose(gripper)
    base_in_tcp = invert_pose(tcp_in_base)
    start = transform_points(base_in_tcp, world.vertices()[index])
    centre = start.mean(axis=0)
    detour = base_in_tcp[:3, :3] @ push * 0.15
    goal = start - centre + np.array([0.0, 0.0, 0.01])
    # Squeezed between the fingers (closing axis y), beside the corner already held
    # on the side it came from: two cloth layers, not one patch through the other.
    side = 1.0 if detour[1] >= 0 else -1.0
    goal[:, 1] = SQUEEZE * goal[:, 1] + side * PINCHED_LAYER_OFFSET_M
    steps = 20
    sim0, wall0 = world.time_s, time.perf_counter()
    control = 0.5 * (start + goal) + detour
    for k in range(1, steps + 1):
        s = k / steps
        # A quadratic Bezier through the detour side: a hand tucking cloth in.
        anchors = (1 - s) ** 2 * start + 2 * s * (1 - s) * control + s**2 * goal
        world.attach(gripper, index, anchors)
        world.step(PINCH_RAMP_S / steps)
    return world.time_s - sim0, time.perf_counter() - wall0


def _turn_to_face(world: ClothWorld, pivot: FloatArray, camera: FloatArray) -> float:
    """The smallest turn about the vertical that puts the towel's widest spread across the view."""
    points = world.vertices()[:, :2] - pivot[:2]
    covariance = points.T @ points
    _, vectors = np.linalg.eigh(covariance)
    spread = vectors[:, 1]
    view = _horizontal(camera - pivot)[:2]
    across = np.array([-view[1], view[0]])
    angle = float(np.arctan2(spread[0] * across[1] - spread[1] * across[0], spread @ across))
    # The spread axis has no sign: pick the turn of at most a quarter revolution.
    if angle > np.pi / 2:
        angle -= np.pi
    elif angle < -np.pi / 2:
        angle += np.pi
    return angle


def _horizontal(vector: FloatArray) -> FloatArray:
    flat = np.array([vector[0], vector[1], 0.0])
    norm = np.linalg.norm(flat)
    if norm < 1e-9:
        raise ValueError("the camera is straight above or below the gripper")
    result: FloatArray = flat / norm
    return result
