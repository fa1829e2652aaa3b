"""Cloth physics: grippers really hold and release, and a corner hang ends corner-down."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.cloth import ClothWorld
from unfold_towel.robots.sim.hanging import HangStyle, hang_towel
from unfold_towel.robots.sim.towel import Corner, TowelSpec

COARSE = 0.05  # fast enough for the suite; the benchmark runs the 2.5 cm grid


def _hung(
    config: CellConfig, seed: int, style: HangStyle = HangStyle.CLEAN
) -> tuple[ClothWorld, Corner]:
    towel = TowelSpec(0.5, 0.8, spacing_m=COARSE)
    world = ClothWorld(towel, list(config.arms), 0.012)
    hanging = hang_towel(
        world,
        config.hold.arm,
        config.hold.tcp_in_base.matrix,
        config.camera.pose_in_base.matrix,
        np.random.default_rng(seed),
        style,
    )
    assert hanging.settled
    return world, hanging.held


def test_towel_spec_rejects_bad_sizes() -> None:
    with pytest.raises(ValueError, match="width_m must be positive"):
        TowelSpec(-0.5, 0.8)
    with pytest.raises(ValueError, match="spacing"):
        TowelSpec(0.05, 0.8, spacing_m=0.04)


def test_random_towels_stay_within_the_size_range() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        towel = TowelSpec.random(rng)
        sides = sorted([towel.width_m, towel.height_m])
        assert sides[0] >= 0.3
        assert sides[1] <= 0.9
        assert 1.0 <= sides[1] / sides[0] <= 2.0 + 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_clean_corner_hang_has_the_opposite_corner_lowest(config: CellConfig, seed: int) -> None:
    world, held = _hung(config, seed)
    towel = world.towel
    lowest = int(np.argmin(world.vertices()[:, 2]))
    assert lowest == towel.corner_vertex(Corner(held.value ^ 3))
    # Hangs from the gripper and does not stretch: the corner-to-corner drop fits the diagonal.
    grip = world.gripper_pose(config.hold.arm)[:3, 3]
    drop = grip[2] - world.vertices()[lowest, 2]
    assert 0.6 * np.hypot(0.5, 0.8) < drop < 1.02 * np.hypot(0.5, 0.8)


def test_grippers_move_and_release_the_cloth(config: CellConfig) -> None:
    world, _ = _hung(config, 3)
    arm = config.hold.arm
    lowest_before = world.vertices()[:, 2].min()
    pose = world.gripper_pose(arm)
    for _ in range(20):  # lift 10 cm over 0.5 s
        pose[2, 3] += 0.005
        world.set_gripper_pose(arm, pose)
        world.step(0.025)
    world.settle(max_s=3.0)
    assert world.vertices()[:, 2].min() - lowest_before == pytest.approx(0.10, abs=0.02)

    # The free gripper closes on the lowest point, then the first one lets go.
    other = next(name for name in config.arms if name != arm)
    low = int(np.argmin(world.vertices()[:, 2]))
    grasp = np.eye(4)
    grasp[:3, 3] = world.vertices()[low]
    world.set_gripper_pose(other, grasp)
    assert world.close(other) >= 1
    world.open(arm)
    assert len(world.pinched(arm)) == 0
    world.settle(max_s=4.0)
    points = world.vertices()
    assert points[low, 2] == pytest.approx(grasp[2, 3], abs=0.02)
    # Now it hangs from the other gripper: the former top is far below it.
    assert points[:, 2].max() < grasp[2, 3] + 0.1
    assert np.median(points[:, 2]) < grasp[2, 3] - 0.2
    world.open(other)
    world.step(1.0)
    # Dropped: the point it held has fallen onto the towel's pile on the floor.
    assert world.vertices()[low, 2] < grasp[2, 3] - 0.3


def test_pinched_fold_holds_extra_cloth(config: CellConfig) -> None:
    # Seed 1: on this coarse grid, seed 4's fold still flutters at the 12 s settle limit.
    world, _ = _hung(config, 1, HangStyle.PINCHED_FOLD)
    assert len(world.pinched(config.hold.arm)) > 3


def _held_by_its_top_corners(config: CellConfig) -> tuple[ClothWorld, TowelSpec]:
    """A 0.5 x 0.4 m towel hanging flat across the view from its two top corners, each
    gripper pointing down with its fingers closing across the towel's plane."""
    towel = TowelSpec(0.5, 0.4, spacing_m=COARSE)
    world = ClothWorld(towel, list(config.arms), 0.012)
    uv = world.grid_uv
    world.set_vertices(np.stack([np.full(len(uv), 0.55), -uv[:, 0], 1.4 - uv[:, 1]], axis=1))
    pointing_down = np.column_stack([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    for name, y in zip(config.arms, (0.0, -0.5), strict=True):
        pose = np.eye(4)
        pose[:3, :3] = pointing_down
        pose[:3, 3] = [0.55, y, 1.4]
        world.set_gripper_pose(name, pose)
        assert world.close(name) == 3  # the corner and the next vertex along each side
    return world, towel


def test_a_corner_turned_in_the_fingers_still_lets_the_towel_hang_open(
    config: CellConfig,
) -> None:
    """A 5 cm grid cannot bend inside a 12 mm pad: held firmly, the caught patch of a
    corner turned in the fingers skews the whole towel (holding every caught vertex
    firmly, as the sim did before, this test fails: the cloth does not come to rest
    in 6 s). Only the pad's vertex is firm; the rest yields."""
    world, towel = _held_by_its_top_corners(config)
    name = list(config.arms)[1]
    start = world.gripper_pose(name)
    for k in range(1, 101):  # turn the fingers 60 degrees about their closing axis
        angle = np.radians(60.0) * k / 100
        c, s = np.cos(angle), np.sin(angle)
        pose = start.copy()
        pose[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]) @ start[:3, :3]
        world.set_gripper_pose(name, pose)
        world.step(0.004)
    assert world.settle(max_s=6.0).settled
    for corner in (Corner.U0_V1, Corner.U1_V1):
        drop = 1.4 - world.vertices()[towel.corner_vertex(corner), 2]
        assert drop >= 0.95 * towel.height_m
    assert np.linalg.norm(world.load(name)[0]) < 2.0


def test_a_wrist_turn_turns_the_hanging_towel(config: CellConfig) -> None:
    """The caught vertices beside the pad's still carry the wrist's turn, as pad
    friction does: the task turns a towel half a revolution to reach its far side."""
    world, held = _hung(config, 5)
    towel = world.towel
    arm = config.hold.arm
    a, b = (towel.corner_vertex(Corner(held.value ^ k)) for k in (1, 2))

    def heading() -> float:
        across = world.vertices()[a] - world.vertices()[b]
        return float(np.degrees(np.arctan2(across[1], across[0])))

    before = heading()
    start = world.gripper_pose(arm)
    for k in range(1, 751):  # half a revolution about the vertical in 3 s
        angle = np.pi * k / 750
        c, s = np.cos(angle), np.sin(angle)
        pose = start.copy()
        pose[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ start[:3, :3]
        world.set_gripper_pose(arm, pose)
        world.step(0.004)
    world.settle(max_s=6.0)
    turned = (heading() - before) % 360.0
    assert turned == pytest.approx(180.0, abs=20.0)


def _flat_with_a_corner_folded_in(config: CellConfig, fold_m: float) -> tuple[ClothWorld, int]:
    """A 0.5 x 0.4 m towel flat across the view, its (0, 0) corner folded in along the
    line u + v = ``fold_m`` so that it lies 1 cm in front of the layer at (fold_m, fold_m);
    returns the world and the corner's vertex."""
    towel = TowelSpec(0.5, 0.4, spacing_m=COARSE)
    world = ClothWorld(towel, list(config.arms), 0.012)
    u, v = world.grid_uv[:, 0].copy(), world.grid_uv[:, 1].copy()
    folded = u + v < fold_m - 1e-9
    u[folded], v[folded] = fold_m - v[folded], fold_m - u[folded]
    x = np.where(folded, 0.54, 0.55)  # the camera looks along +x
    world.set_vertices(np.stack([x, -u, 1.4 - v], axis=1))
    return world, towel.corner_vertex(Corner.U0_V0)


@pytest.mark.parametrize(("fold_m", "sheets"), [(0.0, 1), (0.2, 2)])
def test_a_corner_folded_over_a_layer_is_pinched_with_that_layer(
    config: CellConfig, fold_m: float, sheets: int
) -> None:
    """The ground truth the episode benchmark's grasp tally reads: a gripper closing on a
    corner lying over another layer holds two sheets, on a bare corner one."""
    world, corner = _flat_with_a_corner_folded_in(config, fold_m)
    name = next(iter(config.arms))
    pose = np.eye(4)
    pose[:3, 3] = world.vertices()[corner] + [0.002, 0.0, 0.0]
    world.set_gripper_pose(name, pose)
    assert world.close(name) >= 1
    pinched = world.pinched(name)
    assert corner in pinched
    assert len(world.sheets(pinched)) == sheets
