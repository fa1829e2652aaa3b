"""Scenario tests of the unfolding task on the sim backend: recoveries and safe aborts."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Literal

import numpy as np
import pytest
import unfold_towel.tasks.unfold as unfold_module
from unfold_towel.arms.errors import PlanningError
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.configs.cell import ArmName, CellConfig, FaultConfig, SimConfig, TaskConfig
from unfold_towel.errors import PerceptionError
from unfold_towel.frame import DepthFrame
from unfold_towel.perception.corners import GROUPS, NOT_SQUARE
from unfold_towel.perception.extent import visible_area_m2
from unfold_towel.perception.motion import towel_mask
from unfold_towel.robots.sim.backend import Judgement, SimWorld, sim_cell
from unfold_towel.robots.sim.hanging import HangStyle
from unfold_towel.tasks.hold import tcp_in_camera
from unfold_towel.tasks.infer import perceive
from unfold_towel.tasks.observe import TaskObserver
from unfold_towel.tasks.records import Candidate, Outcome, StepRecord
from unfold_towel.tasks.states import TERMINAL, TRANSITIONS, State, Transition
from unfold_towel.tasks.unfold import (
    EXIT_FAULT,
    SCAN_TURN_RAD,
    SCAN_VIEWS,
    TRIED_WITHIN_M,
    UnfoldTask,
)

from tests.conftest import with_one_layer_gaps


class _WorldWatcher(TaskObserver):
    """An observer that reads the simulated world (ground truth, for judging): the
    scenario hands it the world before the task runs."""

    world: SimWorld | None = None


def run_scenario(
    config: CellConfig,
    planner: GraspPlanner,
    *,
    seed: int = 7,
    faults: list[FaultConfig] | None = None,
    max_regrasps: int = 0,
    size: tuple[float, float] | None = (0.5, 0.4),
    style: Literal["random", "clean", "pinched_fold", "flap_behind"] = "random",
    settle_s: float = 1.0,
    start: Literal["corner", "random_point"] = "corner",
    observers: Sequence[TaskObserver] = (),
    on_world: Callable[[SimWorld], None] | None = None,
    one_layer_gap_m: dict[ArmName, float] | None = None,
) -> tuple[Outcome, SimWorld]:
    """A small towel on a 5 cm grid, so a scenario takes seconds. In seed 7 the free arm
    can reach the first grasp candidates, so the faults of moving parts can strike."""
    sim = SimConfig(
        towel_size_m=size, towel_spacing_m=0.05, style=style, start=start, faults=faults or []
    )
    patience = TaskConfig(settle_s=settle_s, acquire_corner=start == "random_point")
    small = config.model_copy(update={"sim": sim, "task": patience})
    small = with_one_layer_gaps(small, one_layer_gap_m or {})
    _, q = planner.holding_configuration()
    world = SimWorld(small, planner.cell, q, seed)
    for observer in observers:
        if isinstance(observer, _WorldWatcher):
            observer.world = world
    if on_world is not None:
        on_world(world)
    task = UnfoldTask(
        small, planner.cell, planner, sim_cell(world), max_regrasps, observers=observers
    )
    return task.run(), world


def _path(outcome: Outcome) -> list[tuple[str, str]]:
    return [(t.source.value, t.target.value) for t in outcome.transitions]


def _assert_safe(world: SimWorld, outcome: Outcome) -> None:
    """Aborted: arms at rest, nothing running, the holding gripper still closed on cloth."""
    assert outcome.state is State.ABORTED
    assert np.all(world.qd == 0.0)
    assert not world._motions


class _JudgeAtVerify(_WorldWatcher):
    """Ground truth when the frame the robot's spread check decides on is taken."""

    def __init__(self) -> None:
        self.state = State.START
        self.verdicts: list[Judgement] = []

    def transition(self, transition: Transition) -> None:
        self.state = transition.target

    def captured(self, frame: DepthFrame) -> None:
        if self.state is State.VERIFY and self.world is not None:
            self.verdicts.append(self.world.judge())


def _clean_corner_spread(
    config: CellConfig,
    planner: GraspPlanner,
    observers: Sequence[TaskObserver],
    one_layer_gap_m: dict[ArmName, float] | None = None,
) -> Outcome:
    """Seed 3: a clean hang of a 0.35 x 0.34 m towel whose first grasp takes a
    neighbouring corner, and no regrasp to spare."""
    outcome, _ = run_scenario(
        config,
        planner,
        seed=3,
        max_regrasps=0,
        size=None,
        style="clean",
        settle_s=1.5,
        observers=observers,
        one_layer_gap_m=one_layer_gap_m,
    )
    return outcome


def test_a_towel_held_by_a_corner_ends_held_by_two_neighbouring_corners_and_open(
    config: CellConfig, planner: GraspPlanner
) -> None:
    """Seed 3, a clean hang of a 0.35 x 0.34 m towel, and no regrasp to spare: the first
    grasp takes the corner in view, a neighbouring corner; the stretch, headed for 1.5
    times the side estimated from the hang, stops where the cloth pulls taut, short of
    it; the robot's check passes the spread towel, and ground truth agrees that it hangs
    open. (Seed 2, this test's until flying pixels were kept out of the lowest point
    and the spread check, sat at the check's 15% limit for an uneven bottom, just under
    it before that change and just over it after: turned down, though ground truth
    has it open.)"""
    judge = _JudgeAtVerify()
    outcome = _clean_corner_spread(config, planner, [judge])
    path = _path(outcome)
    assert path.index(("check", "spread")) < path.index(("spread", "stretch"))
    started = next(t for t in outcome.transitions if t.target is State.STRETCH)
    stopped = next(t for t in outcome.transitions if t.source is State.STRETCH)
    assert stopped.target is State.VERIFY
    assert stopped.reason.startswith("taut ")
    towards = float(started.reason.split("towards ")[1].split(" m")[0])
    apart = float(stopped.reason.split()[1])
    assert apart < towards - 0.05  # stopped taut short of where it was headed
    truth = judge.verdicts[-1]
    assert truth.corners_held["left"] == "held"
    assert truth.corners_held["right"] in ("neighbour_a", "neighbour_b")
    assert truth.unfolded
    assert path[-1] == ("verify", "done")
    assert outcome.state is State.DONE


class _ApartAtTransitions(_WorldWatcher):
    """The distance between the TCPs at each transition, and the holder's TCP."""

    def __init__(self, planner: GraspPlanner) -> None:
        self.model = planner.cell
        self.apart: list[float] = []
        self.holder_xyz: list[np.ndarray] = []

    def transition(self, transition: Transition) -> None:
        assert self.world is not None
        left, right = (self.model.tcp_pose(self.world.q, arm)[:3, 3] for arm in ("left", "right"))
        self.apart.append(float(np.linalg.norm(left - right)))
        self.holder_xyz.append(left)


def test_a_spread_the_free_arm_cannot_stretch_on_from_is_stretched_by_the_holder(
    config: CellConfig, planner: GraspPlanner, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Seed 3's spread of a neighbouring corner (the first test's), with the free arm's
    stretch refused as a planner refuses one that would bring the grippers too close:
    the holder draws away instead, until the cloth pulls taut, and the towel is
    unfolded from the same grasp rather than let go. (The holder takes any cloth for
    more than one layer, so the handed corner is grasped from as it hangs, unscanned:
    the spread this test was written on.)"""

    def refused(*_: object) -> None:
        raise PlanningError("right trajectory stretch collides: within clearance")

    monkeypatch.setattr(unfold_module, "plan_stretch", refused)
    judge, apart = _JudgeAtVerify(), _ApartAtTransitions(planner)
    outcome = _clean_corner_spread(config, planner, [judge, apart], {"left": 1e-4})
    path = _path(outcome)
    started = path.index(("spread", "stretch"))
    reason = outcome.transitions[started].reason
    assert "cannot stretch" in reason, reason
    assert "left arm draws away" in reason, reason
    stopped = next(k for k, t in enumerate(outcome.transitions) if t.source is State.STRETCH)
    assert outcome.transitions[stopped].target is State.VERIFY
    # The holder, not the free arm, drew the grippers apart.
    assert apart.apart[stopped] > apart.apart[started] + 0.02
    assert np.linalg.norm(apart.holder_xyz[stopped] - apart.holder_xyz[started]) > 0.02
    assert judge.verdicts[-1].unfolded
    assert outcome.state is State.DONE, path


class _JudgeOnEntering(_WorldWatcher):
    """Ground truth whenever the task enters ``state``: INFER for every step's frame (the
    one the task infers from, not the frames that only tell whether the towel still
    moves), SPREAD for what the free gripper holds when it starts a spread."""

    def __init__(self, state: State) -> None:
        self.state = state
        self.verdicts: list[Judgement] = []

    def transition(self, transition: Transition) -> None:
        if transition.target is self.state and self.world is not None:
            self.verdicts.append(self.world.judge())


class _PinchedAfterHandover(_WorldWatcher):
    """Ground truth once the new holder presents the towel: where on the towel each
    gripper's pinched cloth lies."""

    def __init__(self) -> None:
        self.pinched_ab: dict[str, np.ndarray] = {}

    def transition(self, transition: Transition) -> None:
        if transition.source is State.PRESENT and self.world is not None:
            world = self.world
            self.pinched_ab = {
                arm: world.towel_ab[world.cloth.pinched(arm)] for arm in ("left", "right")
            }


def test_a_handed_corner_held_as_one_layer_is_kept_and_the_first_grasp_takes_a_corner(
    config: CellConfig, planner: GraspPlanner
) -> None:
    """Seed 0, a clean hang, with a grasp to spare: the holder's fingers report one layer,
    so the corner handed over is kept as the corner held. The holder turns it through
    the scan's three views, as a hang the cell made itself, and the first grasp goes to
    the corner in view, not to the lowest point: the holder still holds the corner it
    was handed when the towel is spread."""
    judge = _JudgeOnEntering(State.SPREAD)
    outcome, _ = run_scenario(
        config,
        planner,
        seed=0,
        max_regrasps=1,
        style="clean",
        observers=[judge],
    )
    path = _path(outcome)
    assert "holds the towel, one layer" in outcome.transitions[0].reason
    reach = path.index(("plan", "reach"))
    views = [t for t in outcome.transitions[:reach] if "m^2 of towel" in t.reason]
    assert len(views) == SCAN_VIEWS, path[:reach]
    first = outcome.transitions[reach]
    assert "corner in view" in first.reason, first.reason
    assert "a tip" not in first.reason, first.reason
    assert ("check", "handover") not in path[:reach]
    assert judge.verdicts[0].corners_held["left"] == "held"


def test_a_corner_tip_in_view_of_a_handed_corner_held_as_more_than_one_layer_is_grasped_first(
    config: CellConfig, planner: GraspPlanner
) -> None:
    """Seed 1, a corner handed over with a flap tucked behind, one regrasp: the holder's
    fingers report more than one layer, and the first frame shows a tip over a layer,
    which the first grasp takes before the lowest point. The spread fails and the tip
    came with more than one layer too, so the free gripper lets it go and the handed
    hold stays: handed the hold, it would keep its second sheet to the end."""
    outcome, _ = run_scenario(config, planner, seed=1, max_regrasps=1, style="flap_behind")
    path = _path(outcome)
    assert "holds the towel, more than one layer" in outcome.transitions[0].reason
    first = outcome.transitions[path.index(("plan", "reach"))]
    assert "a tip" in first.reason, first.reason
    verdict = next(i for i, (source, _) in enumerate(path) if source == "verify")
    assert path[verdict] == ("verify", "release"), path
    assert "the right gripper's corner came with more than one layer" in (
        outcome.transitions[verdict].reason
    )
    assert ("check", "handover") not in path[:verdict]
    assert "handover" not in {target for _, target in path[verdict:]}
    second = [t for t in outcome.transitions[verdict:] if t.target is State.REACH]
    assert second, path
    assert second[0].reason.startswith("right arm"), second[0].reason


class _ViewAreas(_WorldWatcher):
    """The holder's wrist angle, the towel's visible area and the group of perception's
    likeliest corner in each still frame the task goes on from (to a turn or to
    inference), not the frames that only tell whether the towel still moves."""

    def __init__(self, planner: GraspPlanner) -> None:
        self.planner = planner
        self.last: tuple[float, float, str | None] = (0.0, 0.0, None)
        self.views: list[tuple[State, float, float, str | None]] = []

    def captured(self, frame: DepthFrame) -> None:
        world = self.world
        assert world is not None
        holder: ArmName = "left" if world.holding("left") else "right"
        pixel, point = tcp_in_camera(
            world.cell.tcp_pose(world.q, holder), frame.camera_in_base, frame.intrinsics
        )
        grasp = (float(pixel[0]), float(pixel[1]))
        mask = towel_mask(frame, grasp, point)
        area = 0.0 if mask is None else visible_area_m2(frame, mask)
        corners = () if mask is None else perceive(frame, grasp, point).corners
        self.last = (
            float(world.q[self.planner.cell.arms[holder].q_indices][-1]),
            area,
            corners[0].group if corners else None,
        )

    def transition(self, transition: Transition) -> None:
        if transition.source is State.CAPTURE and transition.target in (State.TURN, State.INFER):
            self.views.append((transition.target, *self.last))


@pytest.fixture(scope="module")
def handed_pinched(
    config: CellConfig, planner: GraspPlanner
) -> tuple[Outcome, SimWorld, _PinchedAfterHandover, _ViewAreas]:
    """Seed 0, a corner handed over with a fold pinched in, one regrasp."""
    spy, views = _PinchedAfterHandover(), _ViewAreas(planner)

    outcome, world = run_scenario(
        config,
        planner,
        seed=0,
        max_regrasps=1,
        style="pinched_fold",
        observers=[spy, views],
    )
    return outcome, world, spy, views


def test_a_corner_handed_over_with_a_fold_pinched_in_is_let_go_for_the_lowest_point(
    handed_pinched: tuple[Outcome, SimWorld, _PinchedAfterHandover, _ViewAreas],
) -> None:
    """Seed 0: the left gripper holds a corner with cloth 19 cm along a side pinched in.
    With a grasp to spare, the first takes the lowest point and the holder lets go: the
    right gripper then holds one corner and nothing else."""
    outcome, world, spy, _ = handed_pinched
    assert world.hanging.extra_pinch_ab is not None
    assert np.hypot(*world.hanging.extra_pinch_ab) > 0.15  # the fold held at the start
    path = _path(outcome)
    assert "right arm to lowest point" in outcome.transitions[path.index(("plan", "reach"))].reason
    assert path[path.index(("retreat", "check")) + 1] == ("check", "handover")
    assert ("return", "present") in path
    assert not len(spy.pinched_ab["left"])
    towel = world.cloth.towel
    corners = np.array(
        [[0, 0], [towel.width_m, 0], [0, towel.height_m], [towel.width_m, towel.height_m]]
    )
    held = spy.pinched_ab["right"]
    distance = np.linalg.norm(held[:, None] - corners[None], axis=2)
    nearest = int(np.argmin(distance.min(axis=0)))
    # All of it in the grid cell at one corner (5 cm spacing); the fold reached 19 cm in.
    assert distance[:, nearest].max() <= 0.08
    assert outcome.regrasps <= 1


def test_a_hang_the_cell_made_is_unfolded_from_the_view_with_the_likeliest_corner(
    handed_pinched: tuple[Outcome, SimWorld, _PinchedAfterHandover, _ViewAreas],
) -> None:
    """Presented after the handover, the towel faces the camera however the lowest point
    was grasped: the new holder's wrist turns through three still views a sixth of a
    revolution apart, then back to the one whose likeliest corner is the most
    corner-like (the widest of those), at that very angle, and the next step infers from
    there."""
    outcome, _, _, views = handed_pinched
    path = _path(outcome)
    presented = path.index(("present", "capture"))
    # Views before the handover: the first step's frame. Then the scan, then the next step's.
    scan = views.views[1 : 1 + SCAN_VIEWS]
    angles = np.array([wrist for _, wrist, _, _ in scan])
    counted = [t.reason for t in outcome.transitions[presented:] if "m^2 of towel" in t.reason]
    assert len(counted) == SCAN_VIEWS, path
    assert np.allclose(np.abs(np.diff(angles)), SCAN_TURN_RAD, atol=0.01), angles
    ranks = [
        (len(GROUPS) if group is None else GROUPS.index(group), -area) for _, _, area, group in scan
    ]
    best = angles[ranks.index(min(ranks))]
    inferred = next(v for v in views.views[1 + SCAN_VIEWS - 1 :] if v[0] is State.INFER)
    assert abs(inferred[1] - best) < 0.01, (inferred, scan)


class _FirstCandidates(TaskObserver):
    """Each inferred step's first candidate, by how many transitions came before it."""

    def __init__(self) -> None:
        self.transitions = 0
        self.firsts: dict[int, Candidate] = {}

    def transition(self, transition: Transition) -> None:
        self.transitions += 1

    def inferred(self, step: StepRecord) -> None:
        if step.candidates:
            self.firsts[self.transitions] = step.candidates[0]


def test_a_hang_showing_nothing_square_is_scanned_before_a_grasp(
    config: CellConfig, planner: GraspPlanner
) -> None:
    """Seed 0, a clean hang, three regrasps: after a grasp let go, the view offers only
    vertices that are not square, which seldom lie at a corner. The holder turns the
    towel through the scan's three views before the free arm grasps anything, and the
    grasp is planned from the best of them without scanning again. (The left gripper
    takes any cloth for more than one layer and the right none, so the clean corner
    handed to the left is let go for the lowest point and the right's hold is its own,
    the path this test was written on before grippers read their gap.)"""
    firsts = _FirstCandidates()
    outcome, _ = run_scenario(
        config,
        planner,
        seed=0,
        max_regrasps=3,
        style="clean",
        observers=[firsts],
        one_layer_gap_m={"left": 1e-4, "right": 1.0},
    )
    path = _path(outcome)
    looked = [i for i, t in enumerate(outcome.transitions) if "nothing square" in t.reason]
    assert looked, path
    at = looked[0]
    assert path[at] == ("infer", "capture")
    reasons = [t.reason for t in outcome.transitions]
    inferred = next(i for i in range(at + 1, len(path)) if path[i][1] == "infer")
    onward = [r for r in reasons[at:inferred] if "turning the wrist" in r]
    assert len(onward) == SCAN_VIEWS - 1, reasons[at:inferred]
    assert "reach" not in {target for _, target in path[at:inferred]}
    assert path[inferred + 1] == ("infer", "plan"), path[at:]
    # The step that started the scan: its first candidate was no square vertex.
    first = firsts.firsts[at]
    assert first.corner_group in (None, NOT_SQUARE), first
    assert not first.handover


def test_a_towel_held_at_a_random_point_is_first_taken_by_a_corner(
    config: CellConfig, planner: GraspPlanner
) -> None:
    judge = _JudgeOnEntering(State.INFER)
    outcome, _ = run_scenario(
        config,
        planner,
        seed=0,
        start="random_point",
        observers=[judge],
    )
    path = _path(outcome)
    assert path[:3] == [("start", "capture"), ("capture", "infer"), ("infer", "plan")]
    assert "lowest point" in outcome.transitions[3].reason
    handover = path.index(("check", "handover"))
    assert ("return", "capture") in path[handover:] or ("present", "capture") in path[handover:]
    # The first frame after the handover: the left gripper let go, the right holds a
    # corner, and the unfolding starts from there.
    held = judge.verdicts[1].corners_held
    assert held["left"] is None
    assert held["right"] is not None
    assert outcome.steps[0].phase == "acquire"
    assert outcome.steps[-1].phase == "unfold"


def test_every_state_reaches_an_end_and_ends_lead_nowhere() -> None:
    for state in State:
        assert (not TRANSITIONS[state]) == (state in TERMINAL)
    reached = {State.START}
    frontier = [State.START]
    while frontier:
        for target in TRANSITIONS[frontier.pop()]:
            if target not in reached:
                reached.add(target)
                frontier.append(target)
    assert reached == set(State)


def test_a_camera_timeout_is_retried(config: CellConfig, planner: GraspPlanner) -> None:
    outcome, _ = run_scenario(config, planner, faults=[FaultConfig(kind="camera_timeout")])
    path = _path(outcome)
    assert path[:3] == [("start", "capture"), ("capture", "capture"), ("capture", "infer")]
    assert "no frame within" in outcome.transitions[1].reason
    # The retry waits for the cloth to settle rather than asking again at once.
    retried, captured = outcome.transitions[1], outcome.transitions[2]
    assert captured.time_s - retried.time_s >= 1.0  # run_scenario's settle_s
    assert outcome.state is not State.ABORTED


def test_an_empty_frame_is_retried(config: CellConfig, planner: GraspPlanner) -> None:
    outcome, _ = run_scenario(config, planner, faults=[FaultConfig(kind="empty_frame")])
    assert _path(outcome)[2] == ("infer", "capture")
    assert "depth image is empty" in outcome.transitions[2].reason
    assert ("infer", "plan") in _path(outcome)


def test_a_camera_that_never_delivers_aborts_safely(
    config: CellConfig, planner: GraspPlanner
) -> None:
    faults = [FaultConfig(kind="camera_timeout", count=10)]
    outcome, world = run_scenario(config, planner, faults=faults)
    _assert_safe(world, outcome)
    assert outcome.exit_code == EXIT_FAULT
    assert "gave up after 3 tries" in outcome.reason
    assert world.holding("left")


def test_a_missed_grasp_tries_the_next_candidate(config: CellConfig, planner: GraspPlanner) -> None:
    faults = [FaultConfig(kind="grasp_miss", arm="right")]
    outcome, _ = run_scenario(config, planner, faults=faults, max_regrasps=1)
    path = _path(outcome)
    missed = next(i for i, t in enumerate(outcome.transitions) if "grasp missed" in t.reason)
    assert path[missed] == ("check", "release")
    assert ("return", "plan") in path[missed:]  # the next candidate, from the same frame
    assert path.count(("plan", "reach")) >= 2


class _GraspsFromHolder(_WorldWatcher):
    """Each planned grasp point, as an offset from the holder's TCP, with the holder."""

    def __init__(self) -> None:
        self.offsets: list[tuple[str, np.ndarray]] = []

    def planned(self, step: StepRecord) -> None:
        world = self.world
        assert world is not None
        assert step.plan is not None
        holder: ArmName = "left" if world.holding("left") else "right"
        tcp = world.cell.tcp_pose(world.q, holder)[:3, 3]
        self.offsets.append((holder, step.plan.waypoint("grasp").pose.position_in_base - tcp))

    def commanding(self, arm: ArmName, trajectory: ArmTrajectory, what: str) -> None:
        """A turn of the holder's wrist, pointing down, turns the points grasped with the
        towel the other way about the vertical."""
        if what == "turn":
            about = -float(trajectory.goal[-1] - trajectory.start[-1])
            c, s = np.cos(about), np.sin(about)
            turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            self.offsets = [(h, turn @ o) for h, o in self.offsets]


class _WristAtTransitions(_WorldWatcher):
    """The holder's wrist angle at each transition, to see the towel turned."""

    def __init__(self, planner: GraspPlanner) -> None:
        self.chain = planner.cell.arms["left"]
        self.angles: list[float] = []

    def transition(self, transition: Transition) -> None:
        assert self.world is not None
        self.angles.append(float(self.world.q[self.chain.q_indices][-1]))


@pytest.fixture(scope="module")
def regrasped(
    config: CellConfig, planner: GraspPlanner
) -> tuple[Outcome, _GraspsFromHolder, _WristAtTransitions]:
    """Seed 10, two regrasps: the first grasp is let go after the spread check, the left
    arm holding; of three grasps, two are made while the same arm holds."""
    grasps, wrist = _GraspsFromHolder(), _WristAtTransitions(planner)

    outcome, _ = run_scenario(config, planner, seed=10, max_regrasps=2, observers=[grasps, wrist])
    return outcome, grasps, wrist


def test_a_point_grasped_and_let_go_is_not_grasped_again_first(
    regrasped: tuple[Outcome, _GraspsFromHolder, _WristAtTransitions],
) -> None:
    """Released, the towel falls back into much the same hang, and the same corner in
    view comes first again."""
    outcome, grasps, _ = regrasped
    pairs = [
        (earlier, later)
        for later in range(len(grasps.offsets))
        for earlier in range(later)
        if grasps.offsets[earlier][0] == grasps.offsets[later][0]
    ]
    assert len(grasps.offsets) == 3, _path(outcome)
    assert pairs, grasps.offsets  # two grasps while the same arm held
    for earlier, later in pairs:
        apart = np.linalg.norm(grasps.offsets[later][1] - grasps.offsets[earlier][1])
        assert apart > TRIED_WITHIN_M, (earlier, later, apart)


def test_a_grasp_let_go_turns_the_towel_to_its_other_face_before_the_next_look(
    regrasped: tuple[Outcome, _GraspsFromHolder, _WristAtTransitions],
) -> None:
    """Let go, the towel falls back into much the same hang, so the same frame would
    offer the same wrong points: the holder turns it half a revolution first."""
    outcome, _, wrist = regrasped
    path = _path(outcome)
    let_go = path.index(("release", "return"))
    assert path[let_go + 1 : let_go + 3] == [("return", "turn"), ("turn", "capture")], path
    turned = wrist.angles[let_go + 2] - wrist.angles[let_go]
    assert abs(abs(turned) - np.pi) < 0.01, turned


def test_a_towel_slipping_from_the_holder_aborts_safely(
    config: CellConfig, planner: GraspPlanner
) -> None:
    outcome, world = run_scenario(config, planner, faults=[FaultConfig(kind="slip")])
    _assert_safe(world, outcome)
    assert outcome.exit_code == EXIT_FAULT
    assert "towel dropped" in outcome.reason


def test_an_arm_that_stops_midway_aborts_safely(config: CellConfig, planner: GraspPlanner) -> None:
    outcome, world = run_scenario(
        config, planner, faults=[FaultConfig(kind="arm_stop", arm="right")]
    )
    _assert_safe(world, outcome)
    assert outcome.exit_code == EXIT_FAULT
    assert "protective stop" in outcome.reason
    assert world.holding("left")


def test_the_last_grasp_let_go_ends_the_run_not_unfolded_at_once(
    config: CellConfig, planner: GraspPlanner
) -> None:
    """Seed 7, no regrasp to spare: the one grasp is spread, turned down and let go, and
    the run ends as the free arm gets home, with no turn or capture after the release.
    (A capture there could only end the same way, or abort on a turned towel showing
    too little of itself, as benchmark seed 1009 did at 11c8ffc.)"""
    outcome, world = run_scenario(config, planner, max_regrasps=0)
    path = _path(outcome)
    assert outcome.state is State.NOT_UNFOLDED, path
    assert outcome.regrasps == 0
    assert outcome.exit_code == 1
    assert path[-2:] == [("release", "return"), ("return", "not_unfolded")], path
    assert "the last grasp let go" in outcome.reason
    assert world.holding("left")


def test_a_spread_turned_down_from_a_holder_of_more_than_one_layer_hands_over_the_hold(
    config: CellConfig, planner: GraspPlanner, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Seed 7, a regrasp to spare, a fold pinched in with the held corner: the holder's
    fingers report more than one layer. With no lowest point to hand the hold over at
    (patched away here, as when it is out of reach), the first grasp goes to a corner in
    view, no tip, and its spread is turned down. The free gripper's fingers report one
    layer, so the holder lets go: the fold pinched in with the held corner would keep
    the towel from opening whatever the free gripper took next."""

    def no_lowest(task: UnfoldTask, step: StepRecord) -> Candidate:
        raise PerceptionError("no lowest point (patched away)")

    monkeypatch.setattr(UnfoldTask, "_lowest", no_lowest)
    outcome, world = run_scenario(config, planner, max_regrasps=1)
    path = _path(outcome)
    assert world.hanging.style is HangStyle.PINCHED_FOLD
    assert "holds the towel, more than one layer" in outcome.transitions[0].reason
    first = outcome.transitions[path.index(("plan", "reach"))]
    assert "corner in view" in first.reason, first.reason
    assert "a tip" not in first.reason, first.reason
    verdict = next(i for i, (source, _) in enumerate(path) if source == "verify")
    assert path[verdict] == ("verify", "handover"), path
    reason = outcome.transitions[verdict].reason
    assert "the right gripper holds one layer at a believed corner" in reason, reason
    after = next(t for t in outcome.transitions[verdict:] if t.target is State.RETURN)
    assert after.reason.startswith("right holds a corner"), after.reason
    assert world.holding("right")


class _ClothAtGrasps(_WorldWatcher):
    """Ground truth: for each grasp, how far the cloth nearest the grasp point moved
    between the frame it was planned on and the fingers closing."""

    def __init__(self) -> None:
        self.at_frame = np.zeros((0, 3))
        self.target: np.ndarray | None = None
        self.moved_m: list[float] = []
        self.reasons: list[str] = []

    def captured(self, frame: DepthFrame) -> None:
        assert self.world is not None
        self.at_frame = self.world.cloth.vertices().copy()

    def planned(self, step: StepRecord) -> None:
        assert step.plan is not None
        self.target = np.asarray(step.plan.waypoint("grasp").pose.position_in_base)

    def transition(self, transition: Transition) -> None:
        self.reasons.append(transition.reason)
        if transition.target is State.CLOSE and self.world is not None:
            assert self.target is not None
            nearest = int(np.argmin(np.linalg.norm(self.at_frame - self.target, axis=1)))
            now = self.world.cloth.vertices()[nearest]
            self.moved_m.append(float(np.linalg.norm(now - self.at_frame[nearest])))


def test_a_swinging_towel_is_grasped_only_once_it_has_come_to_rest(
    config: CellConfig, planner: GraspPlanner
) -> None:
    """The towel is handed to the cell swung out and let go. No frame is planned on until
    the next one, half a second later, agrees with it, so the cloth the grasp was planned
    on is still there when the fingers close. (Planned on the first frame, the cloth
    nearest the grasp point had swung back 9 cm by then.)"""
    spy = _ClothAtGrasps()

    def swinging(world: SimWorld) -> None:
        # Swung out 17 degrees about the gripper and let go.
        top = world.cloth.gripper_pose("left")[:3, 3]
        c, s = np.cos(0.3), np.sin(0.3)
        swing = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        world.cloth.set_vertices(top + (world.cloth.vertices() - top) @ swing.T)

    outcome, _ = run_scenario(config, planner, observers=[spy], on_world=swinging)
    assert any("the towel still moves" in reason for reason in spy.reasons), _path(outcome)
    assert spy.moved_m, _path(outcome)
    assert spy.moved_m[0] < 0.01, spy.moved_m


@pytest.mark.parametrize(("along_m", "grasped"), [(0.45, "on a side"), (2.0, "corner")])
def test_a_point_the_free_arm_could_not_draw_taut_from_is_not_grasped(
    config: CellConfig, planner: GraspPlanner, along_m: float, grasped: str
) -> None:
    """Two candidates below the holder, both in the free arm's reach: first a point on a
    side, then a corner. Mapped 0.45 m along that side, the point is grasped and drawn
    taut; mapped 2 m along it, more than any spread spans, no draw taut is in reach from
    it, and grasping it would cost a regrasp only to let go again: the corner is taken."""
    small = config.model_copy(
        update={"sim": SimConfig(towel_size_m=(0.5, 0.4), towel_spacing_m=0.05)}
    )
    _, q = planner.holding_configuration()
    world = SimWorld(small, planner.cell, q, 7)
    task = UnfoldTask(small, planner.cell, planner, sim_cell(world), max_regrasps=1)
    holder = planner.cell.tcp_pose(q, small.hold.arm)[:3, 3]
    side = Candidate(holder + np.array([0.0, 0.0, -0.3]), 0.2, 0.5, along_m, "on a side")
    corner = Candidate(holder + np.array([0.05, -0.1, -0.3]), 0.0, 0.5, None, "corner")
    task.steps.append(StepRecord(1, "unfold"))
    task._candidates = [side, corner]
    result = task._plan()
    assert result is not None
    assert result[0] is State.REACH, result
    assert task._chosen is not None
    assert task._chosen.source == grasped
