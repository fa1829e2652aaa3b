"""Spreading the towel between two grippers, and judging from a frame that it is spread.

The robot's own check, from what a real cell can see: both grippers hold, they
are nearly a side's length apart, the towel's top runs from one gripper to the
other straight or in a shallow sag (the edge between two held corners is taut),
little cloth hangs out beyond either gripper (as it would if one held a point
inside an edge), and the towel hangs open below them: its bottom runs level from one
gripper to the other, as deep as a towel at most MAX_ASPECT times as long as
wide must hang. Held by the wrong points, or by the right corners with a fold
still pinched in, a towel hangs in a V, a slant or a shallow band instead.
Simulation ground truth judges the same moment separately, in the benchmark.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from unfold_towel.arms.errors import PlanningError
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.ik import GraspPose
from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.configs.cell import ArmName, TableConfig
from unfold_towel.errors import PerceptionError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import (
    FloatArray,
    HomogeneousMatrix,
    JointConfiguration,
    transform_points,
    view_axes,
)
from unfold_towel.perception.detect import detect_features
from unfold_towel.perception.flying_pixels import supported
from unfold_towel.tasks.hold import tcp_in_camera

MIN_APART_FRACTION = 0.8
TOP_BIN_M = 0.02
TOP_WITHIN_M = 0.05
TOP_STRAIGHT_FRACTION = 0.8
TOP_SAG_FRACTION = 0.15
"""Below the line between the grippers, the top edge may sag by this fraction of their
distance where that is more than TOP_WITHIN_M: an edge carrying the cloth's weight hangs
in a curve whose sag grows with its span for the same pull, and the stretch stops at a
pull only TAUT_RATIO times the weight's (a parabola with an end slope of a third sags a
twelfth of its span). On development seed 3522 (a scratch recording of its spread
checks), a towel held by two neighbouring corners 0.60 m apart, open by ground truth,
sagged in one smooth curve to 8.1 cm (a seventh of the span) below the line at its
middle, and was turned down for its top alone. Above the line the limit stays
TOP_WITHIN_M: cloth standing above a gripper is no sag."""
OUTSIDE_M = 0.06
OUTSIDE_FRACTION = 0.15
GRIPPER_RADIUS_M = 0.07
SLAB_M = 0.3
"""Towel points lie within this distance of the grippers along the viewing axis."""
ARM_MARGIN_M = 0.02
"""Points this close to an arm's collision envelope are the arm: the sensor's noise at
2 m is under a centimetre. A gripper's body stands off its TCP by more than
GRIPPER_RADIUS_M: at the hold pose, turned for a view, the holder's reached 7-10 cm to
the side of its TCP and 6 cm above it, and on a 0.30 m spread (development seed 2871,
ground truth open) the top edge's two bins beside the holder read it as cloth 5.6 cm above
the line between the grippers, which turned the spread down."""
TABLE_MARGIN_M = 0.03
"""Points this close to the stand are the stand: its face, 2 m from the camera, reads
about a centimetre off, and a camera to one side sees it beside a long spread."""
BOTTOM_BINS = 10
BOTTOM_SLICES = 5
BOTTOM_UNEVEN_FRACTION = 0.15
"""Between the outermost bins, the towel's bottom may vary by this fraction of its
greatest depth below the grippers: deeper, it hangs in a V or a slant."""
BOTTOM_LEVEL_M = 0.05
"""And by no more than this, for DONE. A free grasp a distance e down the side from its
corner hangs that side of the towel about e higher and turns the towel with it: the
bottom steps by about e, whatever the towel's size, and a corner counts as held within
5 cm (the judge's). A deep towel passes the fraction with a step much larger: on
development episodes (scratch, the verify frames of seeds 2261-2284), the free gripper
holding the side 9 cm below the corner left steps of 7.4 and 7.7 cm in towels hanging
0.46 and 0.55 m, 14% and 13% of their depth, and both ended DONE; three of the four
towels ground truth had open stepped 0.9-4.4 cm (the fourth, 39 cm, hung slanted).
A fold pinched in with the holder steps the bottom too, so the holder's letting go
(:func:`fold_only_at_holder`) does not ask for this."""
MAX_ASPECT = 2.0
"""Towels are taken to be at most twice as long as wide (bath towels are about 1:2)."""
MIN_DEPTH_FRACTION = 0.7 / MAX_ASPECT
"""The towel's median depth below the grippers, as a fraction of their distance: 70% of
the shortest other side a towel spread along its long side can have."""
FOLD_M = 0.4
"""Spread by two neighbouring corners, a towel hangs as one layer. Cloth pinched in with
a corner hangs from that gripper as a second layer in front, and perception finds its
borders inside the outline, starting at the gripper: inner edges hanging from a gripper
(see :func:`inner_edges`) longer than this are such a fold. A sagging towel's ripples
show edges too, but scattered over it: on development episodes, a spread the simulation
judged open had up to 0.36 m of them hanging from a gripper and 2.2 m in all; towels
still folded at the holder, from cloth pinched in with its corner or a flap tucked behind,
had 0.6 to 4.2 m hanging from it."""
HANGS_FROM_M = 0.15
"""An inner edge whose top end lies this close to a gripper's TCP, and at least
FOLD_BORDER_M long, hangs from it."""
FOLD_BORDER_M = 0.2
"""A fold pinched in with a corner hangs from the fingers with its border running well
down from them; a sagging towel's ripples near a gripper are short, and joined at
junctions to more ripples below they add up to as much as a fold's borders. On
development verify frames (scratch): folds at the holder (seed 2004, ground truth not
open; 1033 of the benchmark) hung borders of 0.25-0.39 m from it, and a drawn flap one
of 0.30 m; open spreads showed at most 0.12 m from either gripper, joined to 0.86 m
(seed 2648) and 1.17 m (seed 2782) of ripples below, and both were turned down."""
ACROSS_FRACTION = 0.5
"""An inner edge running across more than this fraction of the grippers' distance is the
border of a second layer, wherever it hangs from: a towel folded up on itself between
the grippers, its lower part hanging behind or in front of the rest. A spread towel's
ripples run down from the grippers: on development verify frames (scratch, seeds
2629-2656), no inner edge of the 8 spreads ground truth had open and the outline passed
ran across more than 34% of the grippers' distance (seed 2648, a fold from the holder;
the other seven, 12%); the one towel folded in half that passed every other test (seed
2654, a 0.52 m side hanging 0.27 m) showed a 0.52 m edge across 81% of it."""
MIN_DIAGONAL_FRACTION = 0.75
"""Spread, the grippers' distance and the depth below them span at least this fraction
of the length the towel hung from one corner (its diagonal, less what folds took)."""
SPREAD_START_FRACTION = 0.7
"""The quick spread goes this fraction of the grippers' present distance (or of the
estimated side, if less): the cloth between them spans at least that distance, perhaps
no more, and the retreat may have drawn it taut. The slow stretch takes it from there."""
STRETCH_FRACTIONS = (1.5, 1.3, 1.15, 1.0)
"""How far the stretch may go, as fractions of the side estimated from the hang: that
estimate is short whenever folds shortened the hang, and the pull, not it, says when to
stop."""
STRETCH_SPEED_SCALE = 0.1
"""Joint limits scaled for the stretch: slow enough that the arm stops within a few
millimetres of where the cloth came taut, and that the pull read is the cloth's weight and
tension, not its swing."""
TAUT_RATIO = 3.0
"""Past the side estimate, the cloth between the grippers is taut when it pulls the free
gripper towards the holder this many times harder than it pulls it down: a slack top
edge hangs in a curve that carries little tension, a straight one carries its sag's load
at a shallow angle."""
TAUT_MIN_N = 1.0
"""... and at least this hard, clear of the sensor's noise when little weight is held."""
PULL_LIMIT_N = 15.0
"""Short of the side estimate, only this pull stops the stretch: the spread that the
estimate asks for is what a towel held by its corners needs (its top edge sags taut well
before it is straight), and this is about what a parallel gripper's pinch holds cloth
against before it slips."""
TAUT_TICKS = 5
"""Readings in a row over the limit: cloth squeezed in the fingers chatters, and one
reading of a spike is not tension."""


@dataclass
class TautWatch:
    """The stretch's stop rule, fed one wrist reading per tick."""

    tare_n: FloatArray
    """The free arm's reading with its gripper empty, just before it closed."""
    side_m: float
    over: int = 0

    def update(
        self, force_n: FloatArray, holder_tcp: HomogeneousMatrix, free_tcp: HomogeneousMatrix
    ) -> tuple[float, float, float] | None:
        """(grippers apart m, pull towards the holder N, pull down N) once the stretch
        should stop; None while it should go on."""
        along, down = pull_along(force_n - self.tare_n, holder_tcp, free_tcp)
        apart = float(np.linalg.norm(free_tcp[:3, 3] - holder_tcp[:3, 3]))
        self.over = self.over + 1 if taut(along, down, apart >= self.side_m) else 0
        return (apart, along, down) if self.over >= TAUT_TICKS else None


@dataclass(frozen=True)
class InnerEdges:
    """Edges perception finds inside the outline of a towel hanging from both grippers,
    by 3D length (m), and how much of that hangs from each gripper."""

    total_m: float
    from_holder_m: float
    from_free_m: float
    widest_across_m: float = 0.0
    """The most any one of them runs across, along the line between the grippers."""


@dataclass(frozen=True)
class SpreadCheck:
    spread: bool
    reason: str
    apart_m: float
    top_straight_fraction: float
    outside_fraction: float
    depth_m: float = 0.0
    """The towel's median depth below the line between the grippers."""
    bottom_uneven_fraction: float = 1.0
    bottom_step_m: float = float("inf")
    """How far the bottom varies between the outermost bins."""
    inner: InnerEdges | None = None
    spread_but_for_folds: bool = False
    """Every test passed but the one for folds and perhaps the level bottom's (a fold
    steps the bottom too): held by its corners, the towel would hang spread if the
    cloth pinched in with them fell open."""
    failed: tuple[str, ...] = ()
    """The tests the spread failed, so that a benchmark can count which of them turn
    down towels ground truth has open. In the order the check applies them: "lost" (the
    free gripper lost the towel), "close" (the grippers too close for the side),
    "no_towel" (none between them), "top" (the top edge not straight), "beyond" (cloth
    beyond a gripper), "uneven" (the bottom, for its depth), "shallow", "short"
    (spanning too little of the hang), "step" (the bottom stepped), "unseen"
    (perception finds no towel), "fold" (hanging from a gripper), "across" (an edge
    across the towel)."""


def shortest_side(hang_m: float) -> float:
    """The shortest side a towel at most MAX_ASPECT times as long as wide can have, hung
    ``hang_m`` (its diagonal) from a corner: all a hang tells of the side to spread."""
    return hang_m / float(np.hypot(1.0, MAX_ASPECT))


def inner_edges(
    frame: DepthFrame, holder_tcp: HomogeneousMatrix, free_tcp: HomogeneousMatrix
) -> InnerEdges | None:
    """The edges inside the outline of the towel hanging from both grippers, lower than
    TOP_WITHIN_M below them (at the top, the fingers hide the outline); None when
    perception finds no towel below either. An edge
    hangs from a gripper when it is a border long enough, its top end within
    :data:`HANGS_FROM_M` of it, or when it meets, at a junction, an inner edge that
    does: a fold's borders hang together."""
    features = None
    for tcp in (holder_tcp, free_tcp):
        pixel, point = tcp_in_camera(tcp, frame.camera_in_base, frame.intrinsics)
        try:
            features = detect_features(frame, (float(pixel[0]), float(pixel[1])), point)
            break
        except PerceptionError:
            continue
    if features is None:
        return None
    a, b = holder_tcp[:3, 3], free_tcp[:3, 3]
    run = b - a
    across = np.array([run[0], run[1], 0.0]) / max(float(np.hypot(run[0], run[1])), 1e-9)
    lengths: dict[int, float] = {}
    tops: dict[int, FloatArray] = {}
    widest = 0.0
    for index, edge in enumerate(features.edges):
        if edge.silhouette:
            continue
        points = transform_points(frame.camera_in_base, np.asarray(edge.points_camera_m))
        t = np.clip((points - a) @ run / max(float(run @ run), 1e-9), 0.0, 1.0)
        if (a[2] + t * run[2] - points[:, 2]).max() <= TOP_WITHIN_M:
            continue
        lengths[index] = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
        tops[index] = points[int(np.argmax(points[:, 2]))]
        widest = max(widest, float(np.ptp(points @ across)))
    neighbours: dict[int, set[int]] = {index: set() for index in lengths}
    for junction in features.junctions:
        met = [index for index in junction.edges if index in lengths]
        for index in met:
            neighbours[index].update(met)

    def hanging_from(tcp: FloatArray) -> float:
        reached = {
            i
            for i, top in tops.items()
            if np.linalg.norm(top - tcp) <= HANGS_FROM_M and lengths[i] >= FOLD_BORDER_M
        }
        frontier = list(reached)
        while frontier:
            for other in neighbours[frontier.pop()] - reached:
                reached.add(other)
                frontier.append(other)
        return sum(lengths[i] for i in reached)

    return InnerEdges(sum(lengths.values()), hanging_from(a), hanging_from(b), widest)


def spread_poses(
    holder_tcp: HomogeneousMatrix,
    free_tcp: HomogeneousMatrix,
    free_base: FloatArray,
    camera_xyz: FloatArray,
    distance_m: float,
) -> list[GraspPose]:
    """The free TCP level with the holder, ``distance_m`` across the view on the free arm's
    side (``free_base``): keeping its orientation first (the cloth in its fingers is not
    twisted), then pointing down, then pointing outwards, for an arm that cannot keep it."""
    holder = holder_tcp[:3, 3]
    towards, lateral = view_axes(holder, camera_xyz)
    side = 1.0 if (free_base - holder) @ lateral >= 0.0 else -1.0
    position = holder + side * distance_m * lateral
    # Fingers closing along the viewing axis, across the towel's plane.
    return [
        GraspPose(position, free_tcp[:3, 2], free_tcp[:3, 1]),
        GraspPose(position, np.array([0.0, 0.0, -1.0]), -towards),
        GraspPose(position, side * lateral, -towards),
    ]


def _spread_targets(
    planner: GraspPlanner, free: ArmName, q: JointConfiguration
) -> Callable[[float], list[GraspPose]]:
    """:func:`spread_poses` at a distance, for the grippers where ``q`` has them."""
    model = planner.cell
    config = model.config
    holder: ArmName = "right" if free == "left" else "left"
    holder_tcp, free_tcp = model.tcp_pose(q, holder), model.tcp_pose(q, free)
    free_base = model.frame_pose(q, config.arms[free].base_link)[:3, 3]
    camera = np.asarray(config.camera.pose_in_base.xyz)
    return lambda distance: spread_poses(holder_tcp, free_tcp, free_base, camera, distance)


def spread_distances(apart_m: float, side_m: float) -> list[float]:
    """Where the quick spread may take the free gripper, in the order to try: most of the
    way the cloth surely spans (:data:`SPREAD_START_FRACTION`) and a little short of it;
    then, for grippers that would collide that close together (the side estimated short
    from a hang that a fold shortened), out to their present distance, which the cloth
    between them spans too."""
    start = SPREAD_START_FRACTION * min(apart_m, side_m)
    further = (SPREAD_START_FRACTION * apart_m, 0.85 * apart_m, apart_m)
    return [start, 0.9 * start, 0.8 * start, *(d for d in further if d > start)]


def plan_spread(
    planner: GraspPlanner,
    free: ArmName,
    q: JointConfiguration,
    distances: Sequence[float],
    label: str,
    came_by: Sequence[FloatArray] = (),
) -> tuple[ArmTrajectory, float]:
    """Draw the free gripper level with the holder, across the view, to the first of
    ``distances`` the arm can reach; returns the move and the distance. Straight there
    first, then through home for an arm low down in a reaching pose (``came_by``: the
    way it came, for :meth:`GraspPlanner.plan_home`)."""
    targets = _spread_targets(planner, free, q)
    errors: list[str] = []

    def via_home(
        arm: ArmName, target: GraspPose, q_start: JointConfiguration, label: str
    ) -> ArmTrajectory:
        return planner.plan_to_pose_via_home(arm, target, q_start, label, came_by)

    for plan in (planner.plan_to_pose, via_home):
        for distance in distances:
            for target in targets(distance):
                try:
                    return plan(free, target, q, label), distance
                except PlanningError as error:
                    errors.append(str(error))
    raise PlanningError(errors[-1] if errors else "no spread pose")


def plan_stretch(
    planner: GraspPlanner,
    free: ArmName,
    q: JointConfiguration,
    side_m: float,
) -> tuple[ArmTrajectory, float]:
    """On from the spread, slowly, along the same line and keeping the gripper's
    orientation, to the farthest of ``STRETCH_FRACTIONS`` of ``side_m`` the arm reaches;
    returns the move and that distance. The task stops it when the cloth pulls taut."""
    targets = _spread_targets(planner, free, q)
    errors: list[str] = []
    for fraction in STRETCH_FRACTIONS:
        distance = fraction * side_m
        target = targets(distance)[0]
        try:
            return planner.plan_to_pose(free, target, q, "stretch", STRETCH_SPEED_SCALE), distance
        except PlanningError as error:
            errors.append(str(error))
    raise PlanningError(errors[-1])


HOLDER_STRETCH_M = (0.3, 0.25, 0.2, 0.15, 0.1, 0.05)
"""How far the holder may draw away from the free gripper, farthest first, when the free
arm's stretch ends at its reach with the cloth still slack: a towel's long side may be
longer than one arm can spread it from the hold pose (about 0.8 m in the default cell:
tests/tasks/test_stretch.py), and a corner held across such a side would fail the spread
check for a sagging top edge, not for being the wrong point."""


def plan_holder_stretch(
    planner: GraspPlanner, holder: ArmName, q: JointConfiguration, extra_m: float
) -> tuple[ArmTrajectory, float]:
    """The holder slowly on along the line from the free gripper, level and keeping its
    orientation, by the largest of ``HOLDER_STRETCH_M`` up to ``extra_m`` it reaches;
    returns the move and that distance."""
    model = planner.cell
    free: ArmName = "right" if holder == "left" else "left"
    holder_tcp, free_tcp = model.tcp_pose(q, holder), model.tcp_pose(q, free)
    away = holder_tcp[:3, 3] - free_tcp[:3, 3]
    away[2] = 0.0
    away /= max(float(np.linalg.norm(away)), 1e-9)
    errors: list[str] = []
    for distance in (d for d in HOLDER_STRETCH_M if d <= extra_m + 1e-9):
        position = holder_tcp[:3, 3] + distance * away
        target = GraspPose(position, holder_tcp[:3, 2], holder_tcp[:3, 1])
        try:
            return (
                planner.plan_to_pose(holder, target, q, "stretch", STRETCH_SPEED_SCALE),
                distance,
            )
        except PlanningError as error:
            errors.append(str(error))
    raise PlanningError(errors[-1] if errors else f"no holder stretch within {extra_m:.2f} m")


def pull_along(
    force_n: FloatArray, holder_tcp: HomogeneousMatrix, free_tcp: HomogeneousMatrix
) -> tuple[float, float]:
    """(towards the holder, downwards), in newtons, of a force on the free gripper."""
    towards = holder_tcp[:3, 3] - free_tcp[:3, 3]
    towards[2] = 0.0
    towards /= max(float(np.linalg.norm(towards)), 1e-9)
    return float(force_n @ towards), float(-force_n[2])


def taut(along_n: float, down_n: float, past_estimate: bool) -> bool:
    """The pull limit holds everywhere: past the estimate, a top edge drawn down hard (the
    holder above the free gripper, or cloth caught under it) pulls down too, and the ratio
    alone let a stretch on development seed 2324 run to 128 N towards the holder."""
    if along_n >= PULL_LIMIT_N:
        return True
    return past_estimate and along_n >= max(TAUT_MIN_N, TAUT_RATIO * abs(down_n))


def fold_only_at_holder(check: SpreadCheck) -> bool:
    """The towel hangs spread but for a fold from the holder: the holder pinched more
    cloth than its corner, which no regrasp by the free arm undoes. The holder lets go
    instead, so the fold falls open and the towel hangs from the corner the free
    gripper took, cleanly; unfolding goes on from there. Anything else wrong with the
    spread (a V, a slant, cloth beyond a gripper) says the free gripper holds no
    corner, and then letting go of the held one would lose it."""
    return (
        check.spread_but_for_folds
        and check.inner is not None
        and check.inner.from_holder_m > FOLD_M >= check.inner.from_free_m
    )


def check_spread(
    frame: DepthFrame,
    holder_tcp: HomogeneousMatrix,
    free_tcp: HomogeneousMatrix,
    free_holding: bool,
    shortest_side_m: float | None,
    table: TableConfig,
    hang_m: float | None = None,
    arm_distance: Callable[[FloatArray], FloatArray] | None = None,
) -> SpreadCheck:
    """Whether the towel hangs spread between the grippers, from one frame.

    ``hang_m`` is how far the towel hung below the holder alone, from a corner: about
    its diagonal. Spread by two neighbouring corners, the distance between the grippers
    and the depth below them are its two sides, so together they span that diagonal;
    a towel still folded or bunched up between the grippers spans less, however straight
    its top and even its bottom look. A fold pinched in with either corner hangs from its
    gripper in front of the towel, and perception sees its borders (:data:`FOLD_M`); a
    towel folded up on itself shows the border of its second layer running across it
    (:data:`ACROSS_FRACTION`).

    ``arm_distance`` gives base-frame points' distance to the robot's links
    (``CellModel.arm_distance`` at the frame's joints): points within
    :data:`ARM_MARGIN_M` of them are the robot, not cloth. Without it, only the balls
    of GRIPPER_RADIUS_M around the TCPs are left out.
    """
    a, b = holder_tcp[:3, 3], free_tcp[:3, 3]
    apart = float(np.linalg.norm(b - a))
    if not free_holding:
        return SpreadCheck(
            False, "the free gripper lost the towel", apart, 0.0, 0.0, failed=("lost",)
        )
    if shortest_side_m is not None and apart < MIN_APART_FRACTION * shortest_side_m:
        return SpreadCheck(
            False,
            f"grippers {apart:.2f} m apart, under {MIN_APART_FRACTION:.0%} of the "
            f"{shortest_side_m:.2f} m the side may be",
            apart,
            0.0,
            0.0,
            failed=("close",),
        )
    camera_xyz = frame.camera_in_base[:3, 3]
    towards, lateral = view_axes((a + b) / 2, camera_xyz)
    valid = supported(frame.depth_m)  # flying pixels below the towel are no bottom
    points = transform_points(frame.camera_in_base, frame.points_camera_m()[valid])
    s_a, s_b = sorted((float(a @ lateral), float(b @ lateral)))
    s = points @ lateral
    mid_depth = float(((a + b) / 2) @ towards)
    keep = (
        (np.abs(points @ towards - mid_depth) <= SLAB_M)
        & (s >= s_a - 0.5)
        & (s <= s_b + 0.5)
        & (points[:, 2] > 0.05)
        & (points[:, 2] <= max(a[2], b[2]) + 0.05)
        & (np.linalg.norm(points - a, axis=1) > GRIPPER_RADIUS_M)
        & (np.linalg.norm(points - b, axis=1) > GRIPPER_RADIUS_M)
        & ~table.near(points, TABLE_MARGIN_M)
    )
    towel = points[keep]
    if arm_distance is not None:
        towel = towel[arm_distance(towel) > ARM_MARGIN_M]
    if len(towel) < 100:
        return SpreadCheck(
            False,
            "no towel in view between the grippers",
            apart,
            0.0,
            0.0,
            failed=("no_towel",),
        )
    s = towel @ lateral
    outside = float(np.mean((s < s_a - OUTSIDE_M) | (s > s_b + OUTSIDE_M)))
    # Points within GRIPPER_RADIUS_M of either TCP were dropped as the gripper's own: no
    # top edge is left there to judge, and on a short spread that reaches past its outer
    # tenths.
    margin = max(0.1 * (s_b - s_a), GRIPPER_RADIUS_M)
    bins = np.arange(s_a + margin, s_b - margin, TOP_BIN_M)
    sag = max(TOP_WITHIN_M, TOP_SAG_FRACTION * apart)
    straight = []
    for lo in bins:
        inside = (s >= lo) & (s < lo + TOP_BIN_M)
        if not inside.any():
            straight.append(False)
            continue
        t = (lo + TOP_BIN_M / 2 - float(a @ lateral)) / (float((b - a) @ lateral) or 1e-9)
        line_z = a[2] + t * (b[2] - a[2])
        drop = line_z - float(towel[inside, 2].max())
        straight.append(-TOP_WITHIN_M <= drop <= sag)
    fraction = float(np.mean(straight)) if straight else 0.0
    depth, step, uneven = _bottom(towel, s, a, b, lateral, s_a, s_b)
    spans = float(np.hypot(apart, depth))
    outline_failed = {
        "top": fraction < TOP_STRAIGHT_FRACTION,
        "beyond": outside > OUTSIDE_FRACTION,
        "uneven": uneven > BOTTOM_UNEVEN_FRACTION,
        "shallow": depth < MIN_DEPTH_FRACTION * apart,
        "short": hang_m is not None and spans < MIN_DIAGONAL_FRACTION * hang_m,
    }
    outline = not any(outline_failed.values())
    # Perception costs more than the rest of the check: only a towel that passes the
    # rest needs it (for the verdict, and for whether a fold at the holder is all that
    # is wrong).
    inner = inner_edges(frame, holder_tcp, free_tcp) if outline else None
    failed = {
        **outline_failed,
        "step": step > BOTTOM_LEVEL_M,
        "unseen": outline and inner is None,
        "fold": inner is not None and max(inner.from_holder_m, inner.from_free_m) > FOLD_M,
        "across": inner is not None and inner.widest_across_m > ACROSS_FRACTION * apart,
    }
    spread = not any(failed.values())
    reason = (
        f"grippers {apart:.2f} m apart, top edge straight over {fraction:.0%}, "
        f"{outside:.1%} of the cloth beyond the grippers, hanging {depth:.2f} m below "
        f"them with a bottom uneven by {uneven:.0%} of its depth ({step * 100:.1f} cm)"
    )
    if hang_m is not None:
        reason += f", spanning {spans:.2f} m of the {hang_m:.2f} m it hung from a corner"
    if outline and inner is None:
        reason += ", and perception finds no towel below either gripper"
    elif inner is not None:
        reason += (
            f", {inner.total_m:.2f} m of edges inside its outline, "
            f"{inner.from_holder_m:.2f} m hanging from the holder and "
            f"{inner.from_free_m:.2f} m from the other gripper, the widest across "
            f"{inner.widest_across_m:.2f} m"
        )
    return SpreadCheck(
        spread,
        reason,
        apart,
        fraction,
        outside,
        depth,
        uneven,
        step,
        inner,
        outline,
        tuple(test for test, failing in failed.items() if failing),
    )


def _bottom(
    towel: FloatArray,
    s: FloatArray,
    a: FloatArray,
    b: FloatArray,
    lateral: FloatArray,
    s_a: float,
    s_b: float,
) -> tuple[float, float, float]:
    """The towel's median depth below the line between the grippers, across the span
    between them, and how far its bottom varies between the outermost bins, in metres
    and as a fraction of its greatest depth (a bin with no cloth counts as depth 0). A
    bin's bottom is the median of the lowest points of its BOTTOM_SLICES slices: one
    column's flying pixels below the bottom, which the sensor leaves there now and then,
    do not move it."""
    if s_b <= s_a:
        return 0.0, float("inf"), 1.0
    count = BOTTOM_BINS * BOTTOM_SLICES
    index = np.floor((s - s_a) / (s_b - s_a) * count).astype(int)
    within = (index >= 0) & (index < count)
    lowest = np.full(count, np.inf)
    np.minimum.at(lowest, index[within], towel[within, 2])
    slices = np.where(np.isfinite(lowest), lowest, np.nan).reshape(BOTTOM_BINS, BOTTOM_SLICES)
    seen = np.isfinite(slices).any(axis=1)
    middle = s_a + (np.arange(BOTTOM_BINS) + 0.5) * (s_b - s_a) / BOTTOM_BINS
    run = float((b - a) @ lateral) or 1e-9
    line_z = a[2] + (middle - float(a @ lateral)) / run * (b[2] - a[2])
    drops = np.zeros(BOTTOM_BINS)
    drops[seen] = line_z[seen] - np.nanmedian(slices[seen], axis=1)
    deepest = float(drops.max())
    if deepest <= 0.0:
        return 0.0, float("inf"), 1.0
    inner = drops[1:-1]
    step = float(inner.max() - inner.min())
    return float(np.median(drops)), step, step / deepest
