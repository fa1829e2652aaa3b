"""The sim backend behind the hardware interface: arms follow, grippers pinch, faults strike."""

from __future__ import annotations

from typing import Literal

import numpy as np
import pytest
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.model import CellModel
from unfold_towel.arms.trajectory import ArmTrajectory, plan_segment
from unfold_towel.configs.cell import ArmName, CellConfig, FaultConfig, SimConfig
from unfold_towel.errors import HardwareError
from unfold_towel.robots.interface import Cell, MotionStatus
from unfold_towel.robots.sim.backend import SimWorld, sim_cell


def small_world(
    config: CellConfig,
    planner: GraspPlanner,
    seed: int = 0,
    faults: list[FaultConfig] | None = None,
    style: Literal["random", "clean", "pinched_fold", "flap_behind"] = "random",
) -> tuple[SimWorld, Cell]:
    """A 0.4 x 0.3 m towel on a 5 cm grid: the same physics, a few seconds to settle."""
    sim = SimConfig(towel_size_m=(0.4, 0.3), towel_spacing_m=0.05, faults=faults or [], style=style)
    small = config.model_copy(update={"sim": sim})
    _, q = planner.holding_configuration()
    world = SimWorld(small, planner.cell, q, seed)
    return world, sim_cell(world)


def _move(cell: CellModel, cell_devices: Cell, offset: float) -> ArmTrajectory:
    chain = cell.arms["right"]
    start = cell_devices.arms["right"].joint_state().position
    return ArmTrajectory(
        "right", chain.joint_names, (plan_segment(chain, "test", start, start + offset),)
    )


def test_an_arm_follows_its_trajectory_and_its_gripper_moves_with_it(
    config: CellConfig, planner: GraspPlanner, cell: CellModel
) -> None:
    world, devices = small_world(config, planner)
    trajectory = _move(cell, devices, 0.2)
    before = world.cloth.gripper_pose("right")[:3, 3].copy()
    motion = devices.arms["right"].execute(trajectory)
    devices.clock.sleep(trajectory.duration_s / 2)
    assert motion.status.value == "running"  # not narrowed: the status changes
    assert np.max(np.abs(devices.arms["right"].joint_state().velocity)) > 0.01
    devices.clock.sleep(trajectory.duration_s / 2 + 0.05)
    assert motion.status is MotionStatus.SUCCEEDED
    state = devices.arms["right"].joint_state()
    np.testing.assert_allclose(state.position, trajectory.goal, atol=1e-9)
    assert np.all(state.velocity == 0.0)
    q = cell.with_arm(cell.home(), "right", state.position)
    np.testing.assert_allclose(
        world.cloth.gripper_pose("right")[:3, 3], cell.tcp_pose(q, "right")[:3, 3], atol=1e-9
    )
    assert np.linalg.norm(world.cloth.gripper_pose("right")[:3, 3] - before) > 0.05


def test_the_towel_hangs_from_gripper_a_and_a_capture_sees_it(
    config: CellConfig, planner: GraspPlanner
) -> None:
    world, devices = small_world(config, planner)
    assert devices.grippers["left"].holding()
    assert not devices.grippers["right"].holding()
    frame = devices.camera.capture(1.0)
    assert frame.depth_m.shape == (480, 640)
    towel_depth = (frame.depth_m > 1.2) & (frame.depth_m < 1.9)  # the towel, 1.55 m away
    assert np.count_nonzero(towel_depth) > 2000
    judgement = world.judge()
    assert judgement.corners_held == {"left": "held", "right": None}
    # Gripper A is handed the towel by its corner: the cloth it pinches starts there.
    left = judgement.corner_distance_m["left"]
    assert left is not None
    assert left < 0.01
    assert judgement.corner_distance_m["right"] is None


def test_truth_measures_a_grasp_s_aim_and_catch_from_the_corners_next_to_the_held_one(
    config: CellConfig, planner: GraspPlanner
) -> None:
    """On the unfolded 0.4 x 0.3 m towel, from the corners next to the handed one (0, 0):
    (0.4, 0) and (0, 0.3)."""
    world, _ = small_world(config, planner)
    vertices = world.cloth.vertices()

    def at(a: float, b: float) -> int:
        return int(np.argmin(np.linalg.norm(world.towel_ab - [a, b], axis=1)))

    def aimed(a: float, b: float) -> float | None:
        held = world.judge().corners_held["left"]
        return world.from_neighbours_m(held, [world.nearest_vertex(vertices[at(a, b)])])

    assert aimed(0.4, 0.0) == pytest.approx(0.0)
    assert aimed(0.4, 0.3) == pytest.approx(0.3)
    assert aimed(0.2, 0.3) == pytest.approx(0.2)
    assert world.from_neighbours_m("held", world.cloth.pinched("right")) is None  # nothing
    assert world.judge().corners_held["right"] is None  # and no corner to measure from
    assert world.from_neighbours_m(None, [at(0.4, 0.0)]) is None
    world.cloth.attach("right", [at(0.3, 0.0), at(0.3, 0.05)])
    assert world.from_neighbours_m("held", world.cloth.pinched("right")) == pytest.approx(0.1)


def test_the_wrist_sensor_feels_the_towel_s_weight_and_its_own_offset(
    config: CellConfig, planner: GraspPlanner
) -> None:
    """Held alone, the towel pulls the holder down by its weight; the empty gripper feels
    nothing but its sensor's offset and noise. Readings a second long, for the cloth
    squeezed in the fingers chatters by a tenth of a newton."""
    world, devices = small_world(config, planner)

    def second(arm: ArmName) -> np.ndarray:
        readings = []
        for _ in range(50):
            readings.append(devices.arms[arm].wrench().force_n)
            devices.clock.sleep(0.02)
        return np.asarray(readings)

    weight = world.cloth.towel.mass_kg * 9.81
    empty, held = second("right"), second("left")
    offsets = {arm: world.sensors._offsets[arm][0] for arm in ("left", "right")}
    assert 0.03 < np.std(empty[:, 2]) < 0.3
    np.testing.assert_allclose(empty.mean(axis=0), offsets["right"], atol=0.05)
    load = held.mean(axis=0) - offsets["left"]
    np.testing.assert_allclose(load, [0.0, 0.0, -weight], atol=0.05)
    devices.grippers["left"].open()
    devices.clock.sleep(0.5)
    np.testing.assert_allclose(second("left").mean(axis=0), offsets["left"], atol=0.05)


def test_an_opened_gripper_drops_the_towel_to_the_floor(
    config: CellConfig, planner: GraspPlanner
) -> None:
    world, devices = small_world(config, planner)
    motion = devices.grippers["left"].open()
    devices.clock.sleep(4.0)  # still-air drag slows the fall
    assert motion.status is MotionStatus.SUCCEEDED
    assert not devices.grippers["left"].holding()
    heights = world.cloth.vertices()[:, 2]
    assert heights.max() < 0.3  # a crumpled heap on the floor
    assert heights.mean() < 0.1
    assert world.judge().on_floor


def test_a_missed_grasp_closes_on_nothing(config: CellConfig, planner: GraspPlanner) -> None:
    world, devices = small_world(config, planner, faults=[FaultConfig(kind="grasp_miss")])
    # Put the right TCP where the left one holds cloth: a normal close would pinch it.
    world.cloth.set_gripper_pose("right", world.cloth.gripper_pose("left"))
    motion = devices.grippers["right"].close()
    world._update_grippers()
    devices.clock.sleep(0.5)
    assert motion.status is MotionStatus.SUCCEEDED
    assert not devices.grippers["right"].holding()
    assert devices.grippers["right"].opening_m() == 0.0  # fingers touching


def test_the_finger_gap_tells_one_layer_from_a_corner_with_more_pinched_in(
    config: CellConfig, planner: GraspPlanner
) -> None:
    """Handed a clean corner, the holder's fingers report one layer; handed one with a
    fold pinched in, more. An open gripper reads its full opening."""
    gripper = config.arms["left"].gripper
    world, clean = small_world(config, planner, style="clean")
    assert world.judge().sheets_held["left"] == 1
    world, pinched = small_world(config, planner, style="pinched_fold")
    assert world.hanging.extra_pinch_ab is not None
    assert 0.0 < clean.grippers["left"].opening_m() <= gripper.one_layer_gap_m
    assert pinched.grippers["left"].opening_m() > gripper.one_layer_gap_m
    assert pinched.grippers["right"].opening_m() == gripper.max_opening_m
    pinched.grippers["left"].open()
    pinched.clock.sleep(0.5)
    assert pinched.grippers["left"].opening_m() == gripper.max_opening_m


def test_camera_faults_time_out_then_deliver_an_empty_frame(
    config: CellConfig, planner: GraspPlanner
) -> None:
    faults = [FaultConfig(kind="camera_timeout"), FaultConfig(kind="empty_frame", at=2)]
    _, devices = small_world(config, planner, faults=faults)
    start = devices.clock.now()
    with pytest.raises(HardwareError, match=r"no frame within 1\.5 s"):
        devices.camera.capture(1.5)
    assert devices.clock.now() - start >= 1.5
    empty = devices.camera.capture(1.5)
    assert np.count_nonzero(empty.depth_m) == 0
    assert np.count_nonzero(devices.camera.capture(1.5).depth_m) > 0


def test_an_arm_that_stops_midway_faults_and_stays_put(
    config: CellConfig, planner: GraspPlanner, cell: CellModel
) -> None:
    _, devices = small_world(config, planner, faults=[FaultConfig(kind="arm_stop", arm="right")])
    trajectory = _move(cell, devices, 0.3)
    motion = devices.arms["right"].execute(trajectory)
    assert motion.wait(trajectory.duration_s + 0.5) is MotionStatus.FAULTED
    assert "protective stop" in motion.message
    position = devices.arms["right"].joint_state().position
    assert 0.05 < np.max(np.abs(position - trajectory.start)) < 0.25


def test_a_motion_can_be_waited_on_with_a_timeout_or_cancelled(
    config: CellConfig, planner: GraspPlanner, cell: CellModel
) -> None:
    _, devices = small_world(config, planner)
    trajectory = _move(cell, devices, 0.2)
    motion = devices.arms["right"].execute(trajectory)
    assert motion.wait(trajectory.duration_s / 3) is MotionStatus.RUNNING
    motion.cancel()
    devices.clock.sleep(0.01)
    assert motion.status is MotionStatus.CANCELLED
    stopped_at = devices.arms["right"].joint_state().position
    devices.clock.sleep(0.5)
    np.testing.assert_array_equal(devices.arms["right"].joint_state().position, stopped_at)
    again = devices.arms["right"].execute(_move(cell, devices, 0.1))
    assert again.wait(10.0) is MotionStatus.SUCCEEDED


def test_the_towel_slips_out_of_the_holding_gripper(
    config: CellConfig, planner: GraspPlanner, cell: CellModel
) -> None:
    """The holding gripper lets go while the other arm moves, as a towel slipping would."""
    _, devices = small_world(config, planner, faults=[FaultConfig(kind="slip")])
    trajectory = _move(cell, devices, 0.1)
    devices.arms["right"].execute(trajectory)
    devices.clock.sleep(trajectory.duration_s / 2 - 0.05)
    assert devices.grippers["left"].holding()
    devices.clock.sleep(0.1)
    assert not devices.grippers["left"].holding()
    assert devices.grippers["left"].opening_m() == 0.0


def test_the_corners_seen_are_the_towels_and_the_free_bottom_one_is_in_view(
    config: CellConfig, planner: GraspPlanner, cell: CellModel
) -> None:
    world, _ = small_world(config, planner, seed=1)
    seen = {corner.name: corner for corner in world.corners_seen()}
    holder = cell.tcp_pose(world.q, config.hold.arm)[:3, 3]
    # The held corner sits between the fingers; the opposite one hangs lowest, in view.
    assert np.linalg.norm(np.array(seen["held"].position_in_base) - holder) < 0.03
    lowest = min(seen.values(), key=lambda corner: corner.position_in_base[2])
    assert lowest.name == "opposite"
    assert lowest.visible
