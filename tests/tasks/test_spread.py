"""The spread check on a drawn frame (a flat towel hanging between the two grippers), and
where the spread goes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from unfold_towel.arms.errors import CollisionError
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.ik import GraspPose
from unfold_towel.configs.cell import CellConfig
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import JointConfiguration
from unfold_towel.robots.sim.sensor_noise import apply_sensor_model
from unfold_towel.tasks.spread import (
    FOLD_M,
    check_spread,
    fold_only_at_holder,
    plan_spread,
    shortest_side,
    spread_distances,
)

from tests.frames import saved_frame

PLANE_X_M = 0.55
TOP_Z_M = 1.4
FLAP_M = 0.03
FLAP_WIDTH_M = 0.25


def _hanging_sheet(
    config: CellConfig,
    width_m: float,
    depth_m: float,
    centre_y_m: float = 0.0,
    flap_at_y_m: float | None = None,
    bottom_step_m: float = 0.0,
    front_layer_m: float | None = None,
    box: tuple[float, float, float, float] | None = None,
    top_sag_m: float = 0.0,
) -> DepthFrame:
    """Depth, through the sensor model, of a flat sheet in the plane x = 0.55 m facing
    the camera, its top edge straight between y = centre +- width/2 at the grippers'
    height, hanging depth_m below; behind it, the front face of the stand the arms sit
    on. With ``flap_at_y_m``, a fold hangs in front of it from the top there, as cloth
    pinched in with the corner does: a triangle from that point, FLAP_M in front,
    widening inwards to FLAP_WIDTH_M 90% of the way down. With ``bottom_step_m``, the
    bottom edge rises linearly by that much from the -y side to the +y side. With
    ``front_layer_m``, a second layer FLAP_M in front hangs across the whole width from
    the top to that depth, as a towel folded up on itself does. ``box`` (y from, y to, z
    from, z to) is a face FLAP_M in front, as a gripper's body shows beside its TCP. With
    ``top_sag_m``, the top edge sags in a parabola that deep at the middle, the bottom
    staying level, as a towel's top edge held by its corners sags under its weight."""
    camera = config.camera
    intrinsics = camera.camera_info.intrinsics
    camera_in_base = camera.pose_in_base.matrix
    v, u = np.mgrid[0 : intrinsics.height_in_pixels, 0 : intrinsics.width_in_pixels]
    rays = np.stack(
        [
            (u - intrinsics.cx_in_pixels) / intrinsics.fx_in_pixels,
            (v - intrinsics.cy_in_pixels) / intrinsics.fy_in_pixels,
            np.ones(u.shape),
        ],
        axis=-1,
    )
    rays_base = rays @ camera_in_base[:3, :3].T
    origin = camera_in_base[:3, 3]
    t = (PLANE_X_M - origin[0]) / rays_base[..., 0]
    hit = origin + t[..., None] * rays_base
    across = 2.0 * (hit[..., 1] - centre_y_m) / width_m
    top = TOP_Z_M - top_sag_m * (1.0 - across**2)
    on_sheet = (np.abs(hit[..., 1] - centre_y_m) <= width_m / 2) & (hit[..., 2] <= top)
    rise = bottom_step_m * (hit[..., 1] - centre_y_m + width_m / 2) / width_m
    on_sheet &= hit[..., 2] >= TOP_Z_M - depth_m + rise
    sheet_t = np.where(on_sheet, t, np.inf)
    # Cloth hanging in front of the sheet (a flap, a front layer) lies FLAP_M nearer.
    towards = np.sign(origin[0] - PLANE_X_M)
    t_flap = (PLANE_X_M + towards * FLAP_M - origin[0]) / rays_base[..., 0]
    flap = origin + t_flap[..., None] * rays_base
    if flap_at_y_m is not None:
        inwards = np.sign(centre_y_m - flap_at_y_m)
        across = (flap[..., 1] - flap_at_y_m) * inwards
        below = (TOP_Z_M - flap[..., 2]) / (0.9 * depth_m)
        on_flap = (across >= 0.0) & (across <= FLAP_WIDTH_M * below) & (below <= 1.0)
        sheet_t = np.where(on_flap, np.minimum(sheet_t, t_flap), sheet_t)
    if front_layer_m is not None:
        on_front = (np.abs(flap[..., 1] - centre_y_m) <= width_m / 2) & (flap[..., 2] <= TOP_Z_M)
        on_front &= flap[..., 2] >= TOP_Z_M - front_layer_m
        sheet_t = np.where(on_front, np.minimum(sheet_t, t_flap), sheet_t)
    if box is not None:
        on_box = (flap[..., 1] >= box[0]) & (flap[..., 1] <= box[1])
        on_box &= (flap[..., 2] >= box[2]) & (flap[..., 2] <= box[3])
        sheet_t = np.where(on_box, np.minimum(sheet_t, t_flap), sheet_t)
    table = config.table
    t_stand = (table.x_range_m[1] - origin[0]) / rays_base[..., 0]
    stand = origin + t_stand[..., None] * rays_base
    on_stand = (stand[..., 1] >= table.y_range_m[0]) & (stand[..., 1] <= table.y_range_m[1])
    on_stand &= (stand[..., 2] >= 0.0) & (stand[..., 2] <= table.height_m)
    # Depth along the optical axis is the ray parameter times the ray's z (1 here).
    exact = np.where(np.isfinite(sheet_t), sheet_t, np.where(on_stand, t_stand, np.inf))
    depth = apply_sensor_model(
        exact, np.ones(exact.shape), intrinsics, camera.sensor, np.random.default_rng(0)
    )
    return DepthFrame(depth, intrinsics, camera_in_base, camera.frame_id, 0.0)


def _tcp(y: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = (PLANE_X_M, y, TOP_Z_M)
    return pose


def test_a_sheet_spread_by_its_corners_passes(config: CellConfig) -> None:
    frame = _hanging_sheet(config, 0.4, 0.3)
    check = check_spread(frame, _tcp(0.2), _tcp(-0.2), True, 0.4, config.table, hang_m=0.5)
    assert check.spread, check.reason
    assert check.failed == ()


def test_a_top_edge_sagging_under_its_weight_passes_and_a_v_does_not(
    config: CellConfig,
) -> None:
    """Development seed 3522: held by two neighbouring corners 0.60 m apart and open, a
    towel's top sagged smoothly 8.1 cm below the line between the grippers at its middle,
    over TOP_WITHIN_M, and the check turned it down. A sag grows with the span; a V,
    the cloth between the grippers drooping a third of their distance, still fails."""
    tcps = (_tcp(0.3), _tcp(-0.3))
    sagging = _hanging_sheet(config, 0.6, 0.4, top_sag_m=0.08)
    check = check_spread(sagging, *tcps, True, 0.6, config.table, hang_m=0.72)
    assert check.spread, check.reason
    v = _hanging_sheet(config, 0.6, 0.4, top_sag_m=0.2)
    check = check_spread(v, *tcps, True, 0.6, config.table, hang_m=0.72)
    assert "top" in check.failed, check.reason


def test_the_holders_body_beside_its_tcp_is_not_the_towels_top(config: CellConfig) -> None:
    """At the hold pose, turned for a view, the holder's gripper body reached 7-10 cm to
    the side of its TCP and 6 cm above it (development seed 2871; here 7-11 cm): outside the ball of
    GRIPPER_RADIUS_M, the top edge's bins beside the holder took it for cloth above the
    line between the grippers and turned down a towel ground truth had open. The arms'
    own envelopes say which points are the robot."""
    box = (0.04, 0.08, 1.40, 1.46)
    frame = _hanging_sheet(config, 0.3, 0.3, box=box)
    free = _tcp(-0.15)
    free[2, 3] += 0.009  # as there: the free gripper a little higher
    plain = check_spread(frame, _tcp(0.15), free, True, 0.3, config.table)
    assert "top" in plain.failed, plain.reason

    def arm_distance(points: np.ndarray) -> np.ndarray:
        low = np.array([PLANE_X_M - 2 * FLAP_M, box[0], box[2]])
        high = np.array([PLANE_X_M + 2 * FLAP_M, box[1], box[3]])
        outside = np.maximum(np.maximum(low - points, points - high), 0.0)
        distance: np.ndarray = np.sqrt((outside**2).sum(axis=1))
        return distance

    check = check_spread(
        frame, _tcp(0.15), free, True, 0.3, config.table, arm_distance=arm_distance
    )
    assert check.spread, check.reason


@pytest.mark.parametrize(("step_m", "spread"), [(0.02, True), (0.09, False)])
def test_a_bottom_stepped_like_a_side_held_below_its_corner_is_not_spread(
    config: CellConfig, step_m: float, spread: bool
) -> None:
    """Held 9 cm down the side from its corner, a towel hangs that side about as much
    higher: its bottom steps by 6-7 cm between the inner bins (seven tenths of the
    span), within 15% of a depth like this one's; held by the corner it hangs level
    within a few centimetres."""
    frame = _hanging_sheet(config, 0.6, 0.5, bottom_step_m=step_m)
    check = check_spread(frame, _tcp(0.3), _tcp(-0.3), True, 0.6, config.table, hang_m=0.78)
    assert check.spread is spread, check.reason
    assert check.failed == (() if spread else ("step",))
    assert check.bottom_step_m == pytest.approx(0.7 * step_m, abs=0.01)
    assert check.bottom_uneven_fraction < 0.15


def test_flying_pixels_below_the_bottom_are_not_cloth(config: CellConfig) -> None:
    """A sheet hanging below the camera's height, the stand behind it, and a sensor that
    returns every border pixel between the two depths: those below its bottom lie on rays
    past it, lower than the sheet, and must not deepen it."""
    sensor = config.camera.sensor.model_copy(
        update={"edge_dropout_probability": 0.0, "edge_flying_probability": 1.0}
    )
    flying = config.model_copy(
        update={"camera": config.camera.model_copy(update={"sensor": sensor})}
    )
    frame = _hanging_sheet(flying, 0.5, 0.7)
    check = check_spread(frame, _tcp(0.25), _tcp(-0.25), True, 0.5, config.table, hang_m=0.86)
    assert check.spread, check.reason
    assert check.depth_m == pytest.approx(0.7, abs=0.02)


def test_a_fold_hanging_from_the_holder_is_seen_and_not_spread(config: CellConfig) -> None:
    """Spread by the right corners with cloth still pinched in beside the held one, the
    towel passes every test of its outline (development seed 2004 ended DONE so, its
    neighbouring corner held, the side 0.68 m spread 0.48 m). Perception sees the fold's
    border inside the outline, hanging from the holder's gripper."""
    plain = check_spread(
        _hanging_sheet(config, 0.4, 0.3), _tcp(0.2), _tcp(-0.2), True, 0.4, config.table
    )
    assert plain.inner is not None
    assert plain.inner.total_m < 0.05, plain.reason
    frame = _hanging_sheet(config, 0.4, 0.3, flap_at_y_m=0.2)
    check = check_spread(frame, _tcp(0.2), _tcp(-0.2), True, 0.4, config.table, hang_m=0.5)
    assert not check.spread
    assert check.spread_but_for_folds
    assert "fold" in check.failed
    assert check.inner is not None
    assert check.inner.from_holder_m > FOLD_M, check.reason
    assert check.inner.from_free_m < 0.05, check.reason


@pytest.mark.parametrize(
    ("name", "holder_xyz", "free_xyz", "shortest_m", "hang_m"),
    [
        # Development episode seed 2782, its first spread check: held by two neighbouring
        # corners, 0.74 m apart, open (`unfold-towel --config configs/robot.yaml --seed 2782
        # --report DIR` at 71a6a19: step_02/spread.png). The bottom corner below the free
        # gripper curls: a 12 cm crease starts 10 cm from the fingers, joined to 1.05 m more.
        (
            "open_spread_free_ripples_depth_mm.png",
            (0.55, 0.0, 1.4),
            (0.572, 0.744, 1.404),
            0.339,
            0.757,
        ),
        # Development episode seed 2648's first spread check, open, 0.86 m of short
        # ripples joined below the holder.
        (
            "open_spread_holder_ripples_depth_mm.png",
            (0.55, -0.1, 1.4),
            (0.532, 0.326, 1.4),
            0.229,
            0.513,
        ),
    ],
)
def test_ripples_joined_below_a_gripper_are_no_fold(
    config: CellConfig,
    name: str,
    holder_xyz: tuple[float, float, float],
    free_xyz: tuple[float, float, float],
    shortest_m: float,
    hang_m: float,
) -> None:
    """Simulated frames of towels spread open by two neighbouring corners, each sheet
    alone in its gripper: perception finds many short edges inside the outline, joined at
    junctions, the top one near a gripper. Each is under FOLD_BORDER_M, so none is a
    fold's border; counted as one, they turned both spreads down."""
    frame = saved_frame(config, Path(__file__).parent / "data" / name)
    holder, free = np.eye(4), np.eye(4)
    holder[:3, 3], free[:3, 3] = holder_xyz, free_xyz
    check = check_spread(frame, holder, free, True, shortest_m, config.table, hang_m)
    assert check.spread, check.reason
    assert check.inner is not None
    assert check.inner.total_m > FOLD_M, check.reason


def test_a_towel_folded_up_on_itself_is_not_spread(config: CellConfig) -> None:
    """Held by two points a side apart with its lower half folded up in front, a towel
    passes every test of its outline, hanging half its side with a level bottom
    (development seed 2654 ended DONE so). The front layer's border runs across it,
    hanging from neither gripper; a spread towel's ripples run down from the grippers."""
    frame = _hanging_sheet(config, 0.6, 0.3, front_layer_m=0.22)
    check = check_spread(frame, _tcp(0.3), _tcp(-0.3), True, 0.5, config.table, hang_m=0.65)
    assert check.spread_but_for_folds, check.reason
    assert not check.spread
    assert check.failed == ("across",)
    assert check.inner is not None
    assert check.inner.widest_across_m > 0.5 * check.apart_m, check.reason
    assert max(check.inner.from_holder_m, check.inner.from_free_m) <= FOLD_M, check.reason
    plain = check_spread(
        _hanging_sheet(config, 0.6, 0.3), _tcp(0.3), _tcp(-0.3), True, 0.5, config.table
    )
    assert plain.spread, plain.reason


def test_only_a_fold_hanging_from_the_holder_alone_has_the_holder_let_go(
    config: CellConfig,
) -> None:
    """The holder lets go when the towel is spread but for a fold hanging from it: no
    regrasp by the free arm undoes cloth pinched in with the held corner, and let go it
    falls open below the corner the free gripper took. Not when the fold hangs from the
    free gripper (it holds no clean corner), nor when the towel is spread."""
    at_holder = _hanging_sheet(config, 0.4, 0.3, flap_at_y_m=0.2)
    at_free = _hanging_sheet(config, 0.4, 0.3, flap_at_y_m=-0.2)
    spread = _hanging_sheet(config, 0.4, 0.3)
    checks = [
        check_spread(frame, _tcp(0.2), _tcp(-0.2), True, 0.4, config.table, hang_m=0.5)
        for frame in (at_holder, at_free, spread)
    ]
    assert [fold_only_at_holder(check) for check in checks] == [True, False, False], [
        check.reason for check in checks
    ]


def test_the_stand_beside_a_long_spread_is_not_taken_for_cloth(config: CellConfig) -> None:
    """A 0.83 m side spread off to one side, as the right arm spreads a long towel: the
    camera, off to that side, sees the stand's face within the slab the check looks in.
    Counted as cloth, it put 24% of the towel "beyond the grippers" of a towel that
    hung open (development seed 2002)."""
    frame = _hanging_sheet(config, 0.83, 0.42, centre_y_m=-0.415)
    check = check_spread(frame, _tcp(0.0), _tcp(-0.83), True, 0.83, config.table)
    assert check.outside_fraction < 0.01, check.reason
    assert check.spread, check.reason


def test_a_long_towel_spread_by_its_short_side_passes(config: CellConfig) -> None:
    """A 0.8 x 0.4 m towel hangs 0.9 m from a corner; spread by its short side, its
    grippers are 0.42 m apart. Taken for a square's, the side would be 0.64 m and the
    spread short of it (development seed 2002 let go of a neighbouring corner so); the
    shortest side a towel with that diagonal may have is 0.40 m."""
    frame = _hanging_sheet(config, 0.42, 0.8)
    square = check_spread(
        frame, _tcp(0.21), _tcp(-0.21), True, 0.9 / np.sqrt(2.0), config.table, hang_m=0.9
    )
    assert not square.spread
    assert "under 80%" in square.reason
    assert square.failed == ("close",)
    check = check_spread(
        frame, _tcp(0.21), _tcp(-0.21), True, shortest_side(0.9), config.table, hang_m=0.9
    )
    assert check.spread, check.reason


def test_a_towel_that_hung_longer_than_its_spread_spans_is_not_spread(
    config: CellConfig,
) -> None:
    """The same picture, but from one corner the towel hung 0.9 m: spread by two
    neighbouring corners it would span about that, so cloth is still folded away."""
    frame = _hanging_sheet(config, 0.4, 0.3)
    check = check_spread(frame, _tcp(0.2), _tcp(-0.2), True, 0.4, config.table, hang_m=0.9)
    assert not check.spread
    assert "spanning 0.50 m of the 0.90 m" in check.reason
    assert check.failed == ("short",)


def test_grippers_too_close_for_the_short_spread_go_straight_to_where_they_are(
    planner: GraspPlanner, q_hold: JointConfiguration
) -> None:
    """A flap folded behind shortened the hang, so the side estimate (0.21 m) is short of
    the cloth that already spans the grippers (0.29 m): side by side that close the free
    gripper has no straight way, and the old distances went through home (on development
    seed 2019 that way collided too, and the grasp was let go)."""
    point = np.array([0.394, -0.139, 1.097])  # below and beside the holder, reached from above
    grasp = planner.plan("right", GraspPose(point, np.array([0.0, 0.0, -1.0])), q_hold)
    q = planner.cell.with_arm(q_hold, "right", grasp.trajectory.goal)
    apart = float(
        np.linalg.norm(
            planner.cell.tcp_pose(q, "left")[:3, 3] - planner.cell.tcp_pose(q, "right")[:3, 3]
        )
    )
    distances = spread_distances(apart, side_m=0.21)
    trajectory, distance = plan_spread(planner, "right", q, distances, "spread")
    assert distances[0] < distance <= apart
    assert [segment.label for segment in trajectory.segments] == ["spread"]  # not via home


def test_a_spread_whose_straight_way_home_collides_backs_off_first(
    planner: GraspPlanner,
) -> None:
    """Development episode 2023: the left gripper took a neighbouring corner low beside
    the stand, its wrist turned far round; no spread pose was reachable straight, and the
    straight joint path home swept the forearm through the wrist, so the corner was let
    go. Home the way :meth:`GraspPlanner.plan_home` goes, backing off first, it spreads."""
    left = [-1.1096, -1.2596, 2.2702, -1.0105, 0.985, 3.979]
    right = [0.3243, -1.1735, 0.7503, -1.1476, -1.5708, 0.8865]
    q = np.array([*left, *right])
    chain = planner.cell.arms["left"]
    with pytest.raises(CollisionError):
        planner.plan_move("left", chain.home, q, "to home")
    distances = [0.229, 0.206, 0.183, 0.257, 0.312, 0.367]
    trajectory, distance = plan_spread(planner, "left", q, distances, "spread")
    assert distance == distances[0]
    assert [segment.label for segment in trajectory.segments] == ["back off", "to home", "spread"]
    assert np.allclose(trajectory.segments[0].start, q[chain.q_indices])


def test_a_small_towel_spread_by_its_corners_passes(config: CellConfig) -> None:
    """A 0.3 m square, the smallest towel the scenarios make, spread by two neighbouring
    corners: the check counts no cloth within GRIPPER_RADIUS_M of either TCP, so no top
    edge is there to judge, and on so short a spread that is more than a tenth of it at
    each end (a development episode let go of a neighbouring corner so)."""
    frame = _hanging_sheet(config, 0.3, 0.3)
    check = check_spread(
        frame, _tcp(0.15), _tcp(-0.15), True, shortest_side(0.42), config.table, hang_m=0.42
    )
    assert check.top_straight_fraction == 1.0, check.reason
    assert check.spread, check.reason
