"""Frames of a physically simulated towel hanging in gripper A, with ground truth."""

from __future__ import annotations

import numpy as np
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.cloth import ClothWorld
from unfold_towel.robots.sim.depth_camera import (
    IdealView,
    capture,
    composite,
    render_ideal,
    room_view,
)
from unfold_towel.robots.sim.edge_truth import edge_junctions, rendered_edges
from unfold_towel.robots.sim.hanging import Hanging, HangStyle, hang_towel
from unfold_towel.robots.sim.scene import SceneMesh, gripper_mesh
from unfold_towel.robots.sim.towel import Corner, TowelSpec
from unfold_towel.robots.sim.truth import (
    CornerTruth,
    FrameTruth,
    SimulatedFrame,
    corner_truths,
    project_point,
)


def hanging_world(
    cell: CellConfig,
    rng: np.random.Generator,
    towel: TowelSpec | None = None,
    style: HangStyle | None = None,
) -> tuple[ClothWorld, Hanging]:
    """A settled towel in the holding gripper at the cell's hold pose."""
    towel = TowelSpec.random(rng) if towel is None else towel
    style = HangStyle.random(rng) if style is None else style
    gripper = cell.arms[cell.hold.arm].gripper
    world = ClothWorld(towel, list(cell.arms), gripper.pinch_radius_m)
    hanging = hang_towel(
        world,
        cell.hold.arm,
        cell.hold.tcp_in_base.matrix,
        cell.camera.pose_in_base.matrix,
        rng,
        style,
    )
    return world, hanging


def moving_scene(world: ClothWorld, cell: CellConfig, held: Corner) -> SceneMesh:
    """The towel and the grippers: what changes from frame to frame."""
    towel_ab = world.towel.towel_coordinates(world.grid_uv, held)
    parts = [SceneMesh.towel(world.vertices(), world.faces, towel_ab)]
    for name, arm in cell.arms.items():
        config = arm.gripper
        opening = 0.0 if len(world.pinched(name)) else config.max_opening_m
        parts.append(gripper_mesh(config, world.gripper_pose(name), opening))
    return SceneMesh.merge(parts)


def cell_view(world: ClothWorld, cell: CellConfig, held: Corner) -> IdealView:
    """The cell's camera view, noise-free: the room, then the towel and the grippers."""
    camera = cell.camera
    moving = render_ideal(
        moving_scene(world, cell, held), camera.pose_in_base.matrix, camera.camera_info.intrinsics
    )
    return composite(room_view(cell), moving)


def seen_corners(
    world: ClothWorld, cell: CellConfig, held: Corner, view_towel_ab: np.ndarray
) -> tuple[CornerTruth, ...]:
    """The four corners, named from ``held``, with their visibility in a rendered view's
    per-pixel towel coordinates."""
    camera = cell.camera
    towel = world.towel
    corners = world.vertices()[[towel.corner_vertex(Corner(held.value ^ k)) for k in range(4)]]
    return corner_truths(
        corners,
        (towel.width_m, towel.height_m),
        view_towel_ab,
        camera.pose_in_base.matrix,
        camera.camera_info.intrinsics,
    )


def observe(
    world: ClothWorld, cell: CellConfig, held: Corner, rng: np.random.Generator
) -> SimulatedFrame:
    """Render the world through the cell's camera: a sensor frame and its ground truth."""
    camera = cell.camera
    camera_in_base = camera.pose_in_base.matrix
    intrinsics = camera.camera_info.intrinsics
    view = cell_view(world, cell, held)
    frame = capture(view, camera, rng, world.time_s)
    towel = world.towel
    edges = rendered_edges(view, (towel.width_m, towel.height_m), towel.spacing_m, intrinsics)
    truth = FrameTruth(
        towel_size_m=(towel.width_m, towel.height_m),
        held_corner=held.name,
        gripper_pixel=project_point(
            world.gripper_pose(cell.hold.arm)[:3, 3], camera_in_base, intrinsics
        ),
        corners=seen_corners(world, cell, held, view.towel_ab),
        towel_ab=view.towel_ab.astype(np.float32),
        edges=tuple(edges),
        junctions=edge_junctions(edges),
        source="physics",
    )
    return SimulatedFrame(frame=frame, truth=truth)


def physics_frame(cell: CellConfig, seed: int, spacing_m: float = 0.025) -> SimulatedFrame:
    """One seeded hanging towel, settled and captured."""
    rng = np.random.default_rng(seed)
    world, hanging = hanging_world(cell, rng, TowelSpec.random(rng, spacing_m))
    observed = observe(world, cell, hanging.held, rng)
    return SimulatedFrame(observed.frame, observed.truth, hanging)
