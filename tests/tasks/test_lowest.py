"""The lowest towel point from a simulated frame, against the cloth's true lowest vertex."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.configs.cell import CellConfig, SimConfig
from unfold_towel.errors import PerceptionError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import transform_points
from unfold_towel.robots.sim.backend import SimWorld, sim_cell
from unfold_towel.tasks.hold import tcp_in_camera
from unfold_towel.tasks.lowest import lowest_towel_point


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_lowest_point_is_the_cloth_s_lowest(
    config: CellConfig, planner: GraspPlanner, seed: int
) -> None:
    sim = SimConfig(towel_size_m=(0.5, 0.4), towel_spacing_m=0.05)
    small = config.model_copy(update={"sim": sim})
    _, q = planner.holding_configuration()
    world = SimWorld(small, planner.cell, q, seed)
    frame = sim_cell(world).camera.capture(1.0)
    _, grasp = tcp_in_camera(
        planner.cell.tcp_pose(q, "left"), frame.camera_in_base, frame.intrinsics
    )
    free = planner.cell.with_arm(q, "right", planner.cell.arms["right"].home)
    keep_out = np.array(
        [
            planner.cell.tcp_pose(free, "right")[:3, 3],
            planner.cell.frame_pose(free, small.arms["right"].flange_link)[:3, 3],
        ]
    )
    lowest = lowest_towel_point(frame, grasp, small.table, keep_out)
    found = transform_points(frame.camera_in_base, lowest)[0]
    vertices = world.cloth.vertices()
    lowest = vertices[np.argmin(vertices[:, 2])]
    # Within a grid cell and a pinch: the gripper closing there takes the lowest cloth
    # (seed 1 hangs folded, shorter than the free gripper at home is low).
    assert abs(found[2] - lowest[2]) < 0.05
    assert np.linalg.norm(found - lowest) < 0.08


def test_an_empty_frame_has_no_lowest_point(config: CellConfig) -> None:
    intrinsics = config.camera.camera_info.intrinsics
    frame = DepthFrame(
        np.zeros((480, 640), dtype=np.float32),
        intrinsics,
        config.camera.pose_in_base.matrix,
        "camera",
        0.0,
    )
    with pytest.raises(PerceptionError, match="empty"):
        lowest_towel_point(frame, np.array([0.0, -0.4, 1.55]), config.table, np.zeros((0, 3)))


@pytest.mark.parametrize("seed", [0, 1])
def test_flying_pixels_below_a_long_towel_are_not_its_lowest_point(
    config: CellConfig, planner: GraspPlanner, seed: int
) -> None:
    """A towel long enough that the stand's front, not its own cloth, lies behind its lower
    border, seen by a sensor that returns every border pixel at a depth between the two (as
    structured-light sensors return some): those pixels lie on rays past the towel, lower
    than any of its cloth, and must not be taken for it."""
    sim = SimConfig(towel_size_m=(0.8, 0.55), towel_spacing_m=0.04, style="clean")
    camera = config.camera.model_copy(
        update={
            "sensor": config.camera.sensor.model_copy(
                update={"edge_dropout_probability": 0.0, "edge_flying_probability": 1.0}
            )
        }
    )
    flying = config.model_copy(update={"sim": sim, "camera": camera})
    _, q = planner.holding_configuration()
    world = SimWorld(flying, planner.cell, q, seed)
    frame = sim_cell(world).camera.capture(1.0)
    _, grasp = tcp_in_camera(
        planner.cell.tcp_pose(q, "left"), frame.camera_in_base, frame.intrinsics
    )
    keep_out = planner.cell.tcp_pose(q, "right")[:3, 3][None]
    found = transform_points(
        frame.camera_in_base, lowest_towel_point(frame, grasp, flying.table, keep_out)
    )[0]
    vertices = world.cloth.vertices()
    lowest = vertices[np.argmin(vertices[:, 2])]
    assert abs(found[2] - lowest[2]) < 0.03
    assert np.linalg.norm(found - lowest) < 0.05
