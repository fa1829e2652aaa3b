"""The unfolding task: a state machine over the hardware interface.

Each state's handler either returns the next state with a reason or returns
nothing and is polled again after a short tick of the cell's clock, so no
state ever blocks on a device; each state has a timeout, and running past it
aborts. Every transition is checked against :data:`TRANSITIONS` and logged.

Roles: the *holder* keeps the towel's corner from the moment one is held to
the end; the *free* arm grasps. An abort leaves the safe state: both arms
stopped, grippers as they are (holding what they hold), nothing more
commanded.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from contextlib import suppress
from dataclasses import replace
from enum import Enum
from typing import Protocol

import numpy as np
from unfold_towel.arms.carry import plan_carry
from unfold_towel.arms.errors import PlanningError
from unfold_towel.arms.grasp_plan import GraspPlan, GraspPlanner
from unfold_towel.arms.ik import GraspPose
from unfold_towel.arms.model import CellModel
from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.configs.cell import ArmName, CellConfig
from unfold_towel.errors import HardwareError, PerceptionError, SafetyError, TopologyError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray, transform_points, view_axes
from unfold_towel.perception.corners import NOT_SQUARE, SQUARE_OVER_CLOTH, CornerCandidate
from unfold_towel.perception.motion import moved_fraction, towel_mask
from unfold_towel.perception.segmentation import BoolImage
from unfold_towel.robots.interface import Cell, Motion, MotionStatus
from unfold_towel.tasks.approach import approach_directions
from unfold_towel.tasks.hold import tcp_in_camera
from unfold_towel.tasks.infer import Inference, Perceived, analyse_perceived, perceive
from unfold_towel.tasks.lowest import lowest_towel_point
from unfold_towel.tasks.observe import TaskObserver
from unfold_towel.tasks.records import Candidate, Outcome, StepRecord
from unfold_towel.tasks.scan import ScanView, scan_view
from unfold_towel.tasks.spread import (
    STRETCH_FRACTIONS,
    TautWatch,
    check_spread,
    fold_only_at_holder,
    plan_holder_stretch,
    plan_spread,
    plan_stretch,
    shortest_side,
    spread_distances,
)
from unfold_towel.tasks.states import TERMINAL, TRANSITIONS, State, Transition
from unfold_towel.topology.grasp import ranked_targets
from unfold_towel.topology.surface import TRUSTED_COVERAGE


class Strategy(Enum):
    TOPOLOGY = "topology"
    """The seed paper's: grasp the visible point nearest a neighbouring corner, once the
    holder holds a lowest point the free arm took (the paper's regrasp)."""
    LOWEST_POINT = "lowest_point"
    """The baseline, no topology: lowest-point regrasping (Osawa et al. 2007,
    Cusumano-Towner et al. 2011) with two arms. The free arm takes the lowest point and
    spreads; if the spread check fails, the other arm lets go and presents, and again."""


TICK_S = 0.02
TRIED_WITHIN_M = 0.05
"""A candidate this close to a point already grasped and let go, relative to the holder,
is that point again: released, the towel falls back into much the same hang."""
COMPUTE_TIMEOUT_S = 60.0
STILL_INTERVAL_S = 0.5
"""Between the two frames that tell whether the towel still moves."""
STILL_FRACTION = 0.05
"""At most this share of the towel's pixels may change between them: a towel at rest
changes 1-2% (the sensor's noise along its outline); one creeping a centimetre in the
interval, 15% or more."""
STILL_WAIT_S = 10.0
"""Looking for a still towel no longer than this: a towel that never comes to rest is
grasped as it is."""
SCAN_TURN_RAD = np.pi / 3
"""The holder's wrist turn between views of a new hang. Turned about the vertical, a
hanging towel shows the same width every half revolution, so views a sixth of a
revolution apart come within 30 degrees of any face."""
SCAN_VIEWS = 3
"""Views of a new hang compared: with SCAN_TURN_RAD, half a revolution in all."""

EXIT_UNFOLDED, EXIT_NOT_UNFOLDED, EXIT_FAULT = 0, 1, 3


class TargetSource(Protocol):
    """Where to grasp in an unfolding step, put before the task's own candidates: for a
    benchmark that measures what the chain after the target loses (``bench episodes
    --targets true`` gives it the true corners). A cell has none: its targets are its own."""

    def targets(self, holder: ArmName, hang_m: float | None) -> list[Candidate]:
        """Empty when the source has nothing to say: the task's own targets are used."""
        ...


class UnfoldTask:
    def __init__(
        self,
        config: CellConfig,
        model: CellModel,
        planner: GraspPlanner,
        cell: Cell,
        max_regrasps: int | None = None,
        observers: Sequence[TaskObserver] = (),
        strategy: Strategy = Strategy.TOPOLOGY,
        dry_run: bool = False,
        targets: TargetSource | None = None,
    ) -> None:
        self.strategy = strategy
        self.target_source = targets
        self.dry_run = dry_run
        """The cell only pretends to move (:mod:`unfold_towel.robots.dry`): the run ends
        PLANNED at the first capture after a command, which could not show its effect."""
        self._commanded = False
        self.config, self.model, self.planner, self.cell = config, model, planner, cell
        self.task = config.task
        self.max_regrasps = self.task.max_regrasps if max_regrasps is None else max_regrasps
        self.observers = tuple(observers)
        self._tickers = tuple(o for o in observers if type(o).tick is not TaskObserver.tick)
        """Only the observers that watch the joints cost a joint-state read per tick."""
        self.holder: ArmName = config.hold.arm
        self.free: ArmName = "right" if self.holder == "left" else "left"
        self._hang_m: float | None = None
        """The farthest the towel hung below the holder alone at an unfolding capture."""
        self.phase = "acquire" if self.task.acquire_corner else "unfold"
        self._own_hold = self.phase == "acquire"
        """The holder's fingers hold one layer of cloth (``_layers``): a corner the cell
        was handed, or took itself, with nothing more pinched in. Short of that, a corner
        may hold more cloth pinched in with it, a fold no grasp by the free arm undoes, so
        the topology strategy's first grasp takes the lowest point (or a corner tip in
        view) and the holder lets go, as the seed paper regrasps when its corners are
        hidden; and a spread that fails with the free gripper holding one layer hands it
        the hold (``_verify``). On the episode benchmark at 3b46d60 (topology, seeds
        1000-1049), 7 of 14 clean hangs unfolded, 1 of 36 with cloth pinched in at the
        corner."""
        self.state = State.START
        self.entered_s = cell.clock.now()
        self.started_s = self.entered_s
        self.transitions: list[Transition] = []
        self.steps: list[StepRecord] = []
        self.regrasps = 0
        self.grasps = 0
        self._turned_for = -1
        """The step index whose frame already shows the towel turned."""
        self._carried_for = -1
        """The grasp count for which the towel was already carried into reach."""
        self._scanned_for = -1
        """The grasp count when the holder last turned the towel through a scan: one scan
        per grasp, so a hang offering nothing square in any view is grasped as it is."""
        self._came_by: dict[ArmName, list[FloatArray]] = {arm: [] for arm in config.arms}
        """Per arm, where each segment it was sent along since it was last sent home
        started: the way back when no other way home is clear."""
        self.capture_failures = 0
        self.fault = False
        self.reason = ""
        self._motion: Motion | None = None
        self._deadline = 0.0
        self._settle_until = 0.0
        self._candidates: list[Candidate] = []
        self._chosen_offset = np.zeros(3)
        """The chosen point from the holder's TCP when it was planned: the holder may move
        (drawing away in a stretch) before the point is let go."""
        self._retreat: ArmTrajectory | None = None
        self._after_return = State.CAPTURE
        self._tare = np.zeros(3)
        """The free arm's wrist force read with its gripper empty, just before it closes:
        the sensor's offset, which the pull of the cloth is read against."""
        self._watch = TautWatch(self._tare, 0.0)
        self._side_m = 0.0
        """The side length the spread and its stretch are planned from."""
        self._holder_hold_q: FloatArray | None = None
        """The holder's joints before it drew away in a stretch: where it takes the towel
        back to when the spread fails."""
        self._tried: list[FloatArray] = []
        """Where the free gripper grasped and let go in the unfolding phase, as offsets
        from the holder's TCP: the next steps try other points first."""
        self._reference: tuple[DepthFrame, BoolImage] | None = None
        """The last frame and its towel since anything was commanded, to tell from the
        next whether the towel still moves."""
        self._looking_since = 0.0
        self._scan: list[ScanView] | None = None
        """While the holder turns a new hang to find the face to unfold from: the views so
        far. None when not looking."""
        self._scan_sign = 1.0

    # --- the loop ------------------------------------------------------------------

    @property
    def _grasps_left(self) -> int:
        """Grasps the unfolding phase may still make: the first one and max_regrasps."""
        return self.max_regrasps + 1 - self.grasps

    @property
    def _chosen(self) -> Candidate | None:
        """The candidate the present step's plan grasps."""
        return self.steps[-1].target if self.steps else None

    def run(self) -> Outcome:
        handlers: dict[State, Callable[[], tuple[State, str] | None]] = {
            State.START: self._start,
            State.CAPTURE: self._capture,
            State.INFER: self._infer,
            State.PLAN: self._plan,
            State.REACH: self._reach,
            State.CLOSE: self._close,
            State.RETREAT: self._retreat_state,
            State.CHECK: self._check,
            State.HANDOVER: self._handover,
            State.TURN: self._turn,
            State.CARRY: self._carry,
            State.TAUT: self._taut,
            State.VIEW: self._view,
            State.PRESENT: self._present,
            State.SPREAD: self._spread,
            State.STRETCH: self._stretch,
            State.VERIFY: self._verify,
            State.RELEASE: self._release,
            State.RETURN: self._return,
        }
        clock = self.cell.clock
        while self.state not in TERMINAL:
            try:
                dropped = self._dropped()
                result = dropped or handlers[self.state]()
            except (HardwareError, SafetyError) as error:
                self.fault = True
                result = (State.ABORTED, str(error))
            except PlanningError as error:  # no safe motion: stop where we are
                result = (State.ABORTED, str(error))
            if result is not None:
                self._go(*result)
                continue
            if self._tickers:
                q, now = self._q_cell(), clock.now()
                for observer in self._tickers:
                    observer.tick(q, now)
            if clock.now() - self.entered_s > self._timeout():
                self.fault = True
                self._go(
                    State.ABORTED, f"{self.state.value} timed out after {self._timeout():.1f} s"
                )
                continue
            clock.sleep(TICK_S)
        if self.state is State.ABORTED:
            self.cell.stop()
        code = {
            State.DONE: EXIT_UNFOLDED,
            State.PLANNED: EXIT_UNFOLDED,
            State.NOT_UNFOLDED: EXIT_NOT_UNFOLDED,
        }.get(self.state, EXIT_FAULT if self.fault else EXIT_NOT_UNFOLDED)
        return Outcome(
            self.state,
            code,
            self.reason,
            self.regrasps,
            self.steps,
            self.transitions,
            clock.now() - self.started_s,
        )

    def _go(self, target: State, reason: str) -> None:
        if target not in TRANSITIONS[self.state]:
            raise AssertionError(f"no transition {self.state.value} -> {target.value}")
        transition = Transition(self.cell.clock.now(), self.state, target, reason, len(self.steps))
        self.transitions.append(transition)
        for observer in self.observers:
            observer.transition(transition)
        if target in TERMINAL:
            self.reason = reason
            if self.steps and not self.steps[-1].outcome:
                self.steps[-1].outcome = f"{target.value}: {reason}"
        self.state = target
        self.entered_s = self.cell.clock.now()

    def _timeout(self) -> float:
        task = self.task
        if self.state in (
            State.REACH,
            State.RETREAT,
            State.SPREAD,
            State.STRETCH,
            State.TAUT,
            State.RETURN,
            State.PRESENT,
            State.TURN,
            State.CARRY,
        ):
            return self._deadline + task.motion_timeout_margin_s + task.settle_s
        if self.state in (State.CLOSE, State.RELEASE, State.HANDOVER):
            return task.gripper_timeout_s + task.settle_s
        if self.state in (State.CAPTURE, State.VERIFY, State.VIEW):
            return task.capture_timeout_s * (task.capture_retries + 2) + task.settle_s
        return COMPUTE_TIMEOUT_S

    def _dropped(self) -> tuple[State, str] | None:
        if self.state in (State.START, State.HANDOVER):
            return None
        if not self.cell.grippers[self.holder].holding():
            self.fault = True
            return State.ABORTED, f"towel dropped: the {self.holder} gripper holds nothing"
        return None

    def _wait(self, done: State, what: str) -> tuple[State, str] | None:
        """Poll the running motion: on to ``done`` when it succeeds, abort when it fails."""
        assert self._motion is not None
        status = self._motion.status
        if status is MotionStatus.RUNNING:
            return None
        if status is MotionStatus.SUCCEEDED:
            return done, f"{what} done"
        self.fault = True
        return State.ABORTED, f"{what} {status.value}: {self._motion.message}"

    def _motion_settled(self, what: str) -> tuple[bool, tuple[State, str] | None]:
        """Whether the running motion has ended and the cloth has had ``task.settle_s`` to
        come to rest since, and the abort if the motion failed. ``_settle_until < 0``
        marks a motion still to finish: starting a motion sets it so."""
        assert self._motion is not None
        if self._settle_until < 0:
            result = self._wait(State.CAPTURE, what)
            if result is None or result[0] is State.ABORTED:
                return False, result
            self._settle_until = self.cell.clock.now() + self.task.settle_s
        return self.cell.clock.now() >= self._settle_until, None

    def _execute(self, arm: ArmName, trajectory: ArmTrajectory, what: str) -> None:
        """Send ``trajectory`` to ``arm``, shown to the observers first; its motion and its
        deadline become the ones the present state waits on."""
        for observer in self.observers:
            observer.commanding(arm, trajectory, what)
        self._commanded = True
        self._reference = None
        self._motion = self.cell.arms[arm].execute(trajectory)
        self._deadline = trajectory.duration_s
        if what == "return":
            self._came_by[arm] = []
        else:
            self._came_by[arm].extend(segment.start for segment in trajectory.segments)

    def _grip(self, arm: ArmName, close: bool) -> None:
        gripper = self.cell.grippers[arm]
        self._commanded = True
        self._reference = None
        self._motion = gripper.close() if close else gripper.open()

    def _capture_frame(self, retry: State) -> DepthFrame | tuple[State, str]:
        """A new frame, or where to go without one: a retry, an abort, or in a dry run the
        end once something was commanded (the frame could not show it)."""
        if self.dry_run and self._commanded:
            return State.PLANNED, "dry run: planned; a new frame would not show the motions"
        try:
            frame = self.cell.camera.capture(self.task.capture_timeout_s)
        except HardwareError as error:
            return self._capture_failed(str(error), retry)
        for observer in self.observers:
            observer.captured(frame)
        return frame

    def _q_cell(self) -> FloatArray:
        q = self.model.home()
        for arm in ("left", "right"):
            q = self.model.with_arm(q, arm, self.cell.arms[arm].joint_state().position)
        return q

    # --- states --------------------------------------------------------------------

    def _start(self) -> tuple[State, str] | None:
        if not self.cell.grippers[self.holder].holding():
            self.fault = True
            return State.ABORTED, f"no towel: the {self.holder} gripper holds nothing at start"
        if self.phase != "unfold":
            return State.CAPTURE, f"{self.holder} gripper holds the towel; {self.phase} phase"
        self._own_hold, layers = self._layers(self.holder)
        said = f"{self.holder} gripper holds the towel, {layers}; {self.phase} phase"
        if self._own_hold and self.strategy is Strategy.TOPOLOGY and not self.dry_run:
            # Kept as the corner held, it is turned to the face to unfold from as a hang
            # the cell made itself is after a handover (_present): the lowest point's
            # grasp is saved, not the look. A dry run's wrist turns nothing its camera
            # could see, so it plans from the towel as it hangs.
            return self._start_scan(said)
        return State.CAPTURE, said

    def _start_scan(self, said: str) -> tuple[State, str]:
        """Look for the face to unfold from (``_scan_view``) before the next grasp."""
        self._scan = []
        self._scanned_for = self.grasps
        return State.CAPTURE, f"{said}; turning it to the face to unfold from"

    def _layers(self, arm: ArmName) -> tuple[bool, str]:
        """Whether ``arm``'s closed fingers hold one layer of cloth, by the gap they report
        (a corner caught with a second sheet, or with a fold pinched in, reads thicker),
        and that said for the log; from one reading, a round trip to a real gripper."""
        gap = self.cell.grippers[arm].opening_m()
        one = gap <= self.config.arms[arm].gripper.one_layer_gap_m
        return one, f"{'one layer' if one else 'more than one layer'} ({gap * 1000:.1f} mm)"

    def _capture(self) -> tuple[State, str] | None:
        if self.cell.clock.now() < self._settle_until:
            return None
        frame = self._capture_frame(State.CAPTURE)
        if not isinstance(frame, DepthFrame):
            return frame
        waiting = self._unsettled(frame)
        if waiting is not None:
            self._settle_until = self.cell.clock.now() + STILL_INTERVAL_S
            # The first frame only starts looking; a towel seen moving is logged.
            return (State.CAPTURE, waiting) if waiting else None
        if self._scan is not None:
            scanned = self._scan_view(frame)
            if scanned is not None:
                return scanned
        self.steps.append(StepRecord(len(self.steps) + 1, self.phase, frame=frame))
        return State.INFER, f"frame at t = {frame.stamp_s:.2f} s"

    def _scan_view(self, frame: DepthFrame) -> tuple[State, str] | None:
        """Score this still view of a new hang and turn the holder's wrist on to the next,
        or back to the best seen (``ScanView.rank``); None when this view is the best, to
        be inferred at once. Back to that very angle: a face's mirror, half a revolution
        on, is as wide but shows other layers and corners."""
        assert self._scan is not None
        chain = self.model.arms[self.holder]
        q_holder = self._q_cell()[chain.q_indices]
        mask = self._reference[1] if self._reference is not None else None
        view = scan_view(frame, float(q_holder[-1]), *self._grasp_in_view(frame), mask)
        if not self._scan:
            last = view.wrist_rad + (SCAN_VIEWS - 1) * SCAN_TURN_RAD
            self._scan_sign = 1.0 if self._wrist_at(q_holder, (last,)) else -1.0
        self._scan.append(view)
        seen = f"view {len(self._scan)}: {view.describe()}"
        if len(self._scan) < SCAN_VIEWS:
            onward = self._wrist_at(q_holder, (view.wrist_rad + self._scan_sign * SCAN_TURN_RAD,))
            if onward:
                self._turn_wrist(onward[0])
                return State.TURN, f"{seen}; turning the wrist {np.degrees(SCAN_TURN_RAD):.0f} deg"
        best = min(self._scan, key=ScanView.rank)
        self._scan = None
        if best is view:
            return None
        self._turn_wrist(self._wrist_at(q_holder, (best.wrist_rad,))[0])
        return State.TURN, f"{seen}; turning back to the best, {best.describe()}"

    def _unsettled(self, frame: DepthFrame) -> str | None:
        """None when the towel has come to rest by this frame, as far as frames can tell:
        it changed little since the last one; or nothing can be told (no towel in view,
        which inference reports, or looking has taken STILL_WAIT_S). Else why to look
        again STILL_INTERVAL_S later, "" for the first look since a command (or since
        the start: a towel just handed to the cell may still swing)."""
        now = self.cell.clock.now()
        mask = towel_mask(frame, *self._grasp_in_view(frame))
        reference = self._reference
        self._reference = None if mask is None else (frame, mask)
        if mask is None:
            return None
        if reference is None:
            self._looking_since = now
            return ""
        fraction = moved_fraction(*reference, frame, mask)
        if fraction <= STILL_FRACTION or now - self._looking_since > STILL_WAIT_S:
            return None
        return (
            f"the towel still moves: {fraction:.1%} of it changed in "
            f"{frame.stamp_s - reference[0].stamp_s:.1f} s; looking again"
        )

    def _grasp_in_view(self, frame: DepthFrame) -> tuple[tuple[float, float], FloatArray]:
        """The holder's TCP in the frame, from forward kinematics: pixel and optical point."""
        holder_tcp = self.model.tcp_pose(self._q_cell(), self.holder)
        pixel, point = tcp_in_camera(holder_tcp, frame.camera_in_base, frame.intrinsics)
        return (float(pixel[0]), float(pixel[1])), point

    def _capture_failed(self, why: str, retry: State = State.CAPTURE) -> tuple[State, str]:
        self.capture_failures += 1
        if self.capture_failures > self.task.capture_retries:
            self.fault = True
            return State.ABORTED, f"{why}; gave up after {self.capture_failures} tries"
        # The same still cloth would fail the same way at once: a swinging towel or a
        # camera that hiccupped is given the settling time first.
        self._settle_until = self.cell.clock.now() + self.task.settle_s
        return retry, f"{why}; retrying the capture after {self.task.settle_s:.1f} s"

    def _infer(self) -> tuple[State, str] | None:
        result = self._infer_own()
        source = self.target_source
        if (
            source is None
            or self.phase != "unfold"
            or result is None
            or result[0] is not State.PLAN
        ):
            return result
        given = source.targets(self.holder, self._hang_m)
        if not given:
            return result
        # The source's targets stand for the corner itself: a lowest point to hand the
        # hold over at would only come in their way.
        self._candidates = given + [c for c in self._candidates if not c.handover]
        self.steps[-1].candidates = list(self._candidates)
        return State.PLAN, f"{len(given)} given targets, then {result[1]}"

    def _infer_own(self) -> tuple[State, str] | None:
        step = self.steps[-1]
        assert step.frame is not None
        frame = step.frame
        grasp_pixel, point = self._grasp_in_view(frame)
        step.grasp_pixel, step.grasp_point = grasp_pixel, point
        try:
            if self.phase == "acquire":
                self._candidates = [self._lowest(step)]
            elif self.strategy is Strategy.LOWEST_POINT:
                lowest = self._lowest(step)
                self._candidates = [
                    Candidate(lowest.point_in_base, 0.0, None, None, "lowest point (baseline)")
                ]
            else:
                # The hang measures the towel for the spread; without it, perception decides.
                with suppress(PerceptionError):
                    self._lowest_point(step)
                perceived = perceive(frame, grasp_pixel, point)
                try:
                    step.inference = analyse_perceived(frame, perceived)
                except TopologyError as error:
                    if not perceived.corners:
                        raise
                    step.outcome = f"{error}; going by the corners in view"
                    self._candidates = self._corner_candidates(perceived.corners, frame)
                else:
                    self._candidates = self._unfold_candidates(step.inference, frame)
                self._candidates = self._untried_first(self._candidates)
                if not self._own_hold and self._grasps_left >= 2:
                    # Only with a grasp to spare after it; the others stay behind it, for
                    # a lowest point out of reach. A corner tip over a layer is taken
                    # before it: that is a corner far more often than not.
                    with suppress(PerceptionError):
                        self._candidates.insert(0, self._lowest(step))
                    self._candidates = self._tip(perceived, frame) + self._candidates
        except PerceptionError as error:
            step.outcome = str(error)
            return self._capture_failed(str(error))
        except TopologyError as error:
            # The towel is in view but its features make no hanging towel: another
            # capture shows the same cloth, so change the cloth instead. Taking the lowest
            # point (the opposite corner) and letting go of the held one, the paper's
            # regrasp, hangs the folds at the present grasp point open.
            step.outcome = str(error)
            if self._grasps_left <= 0:
                return State.NOT_UNFOLDED, f"{error}; regrasps used up"
            try:
                self._candidates = [self._lowest(step)]
            except PerceptionError as lost:
                return self._capture_failed(str(lost))
            step.candidates = list(self._candidates)
            for observer in self.observers:
                observer.inferred(step)
            return State.PLAN, f"{error}: regrasp at the lowest point"
        self.capture_failures = 0
        step.candidates = list(self._candidates)
        for observer in self.observers:
            observer.inferred(step)
        if not self._candidates:
            return self._capture_failed("no pinchable point in view")
        if self._nothing_square_first():
            self._scanned_for = self.grasps
            self._scan = []
            step.outcome = "nothing square in view"
            return State.CAPTURE, "nothing square in view; turning the towel through a scan"
        return State.PLAN, f"{len(self._candidates)} grasp candidates"

    def _nothing_square_first(self) -> bool:
        """Whether the first candidate is a vertex that is not square, or a mapped target,
        with no scan since the last grasp and a grasp left to make. Those lie at a corner
        next to the held one in 1-8% of their listings (``bench targets`` by kind, in the
        README), a square vertex in 21-28%, a tip over a layer in half or more; other
        views of the same hang show other vertices, and looking costs no grasp."""
        first = self._candidates[0]
        return (
            self.phase == "unfold"
            and self.strategy is Strategy.TOPOLOGY
            and not first.handover
            and first.corner_group in (None, NOT_SQUARE)
            and self._scanned_for != self.grasps
            and self._grasps_left > 0
        )

    def _tip(self, perceived: Perceived, frame: DepthFrame) -> list[Candidate]:
        """The likeliest corner in view, when it is a tip over a layer and not tried yet:
        grasped from a handed hold before the lowest point. On development frames such a
        tip was a corner next to the held one far more often than any other candidate,
        and taking it saves the grasp the lowest point costs whenever the towel then
        spreads; when it does not, the free gripper keeps the tip as the new corner held,
        as it would the lowest point, if its fingers hold one layer (as it keeps any
        believed corner then, ``_verify``)."""
        tips = [c for c in perceived.corners[:1] if c.group == SQUARE_OVER_CLOTH]
        holder = self._holder_xyz()
        return [
            replace(candidate, source=f"{candidate.source}, a tip")
            for candidate in self._corner_candidates(tips, frame)
            if not self._was_tried(candidate, holder)
        ]

    def _lowest(self, step: StepRecord) -> Candidate:
        assert step.frame is not None
        point = transform_points(step.frame.camera_in_base, self._lowest_point(step))[0]
        return Candidate(point, None, None, None, "lowest point", handover=True)

    def _lowest_point(self, step: StepRecord) -> FloatArray:
        """The lowest towel point in the optical frame. In the unfolding phase it also keeps
        the farthest the towel has hung below the holder alone in this run: hung from a
        corner that is about its diagonal (the lowest point is the opposite corner); folds
        and twists only shorten it, and no two points of the towel lie farther apart than
        the diagonal, so the longest hang seen is the best estimate of it."""
        assert step.frame is not None
        assert step.grasp_point is not None
        frame = step.frame
        q = self._q_cell()
        flange = self.config.arms[self.free].flange_link
        keep_out = np.array(
            [self.model.tcp_pose(q, self.free)[:3, 3], self.model.frame_pose(q, flange)[:3, 3]]
        )
        lowest = lowest_towel_point(frame, step.grasp_point, self.config.table, keep_out)
        if self.phase == "unfold":
            hang = float(np.linalg.norm(lowest - step.grasp_point))
            self._hang_m = hang if self._hang_m is None else max(hang, self._hang_m)
        return lowest

    def _unfold_candidates(self, inference: Inference, frame: DepthFrame) -> list[Candidate]:
        """The mapping's targets first when its layers account for the towel; otherwise
        the corners in view first, as a mapping built on edges that were not the
        towel's points nowhere in particular."""
        result = inference.result
        width, height = result.analysis.best.size_m
        targets = ranked_targets(result.analysis, self.task.grasp_candidates)
        mapped = [
            Candidate(
                transform_points(frame.camera_in_base, np.array(t.point_camera_m))[0],
                t.distance_to_corner_m,
                width if t.corner == "upper" else height,
                float(np.hypot(*t.towel_coords_m)),
                f"topology: {t.corner} corner",
                width if t.corner == "upper" else height,
            )
            for t in targets
        ]
        corners = self._corner_candidates(inference.corners, frame)
        if inference.coverage >= TRUSTED_COVERAGE:
            return mapped + corners
        return corners + mapped

    def _corner_candidates(
        self, corners: Sequence[CornerCandidate], frame: DepthFrame
    ) -> list[Candidate]:
        """Taken for the corner itself: once held, the towel is spread and checked, along
        the side of a square with the diagonal it hangs by (no mapping gives its size)."""
        side = shortest = None
        if self._hang_m is not None:
            side = self._hang_m / np.sqrt(2.0)
            shortest = shortest_side(self._hang_m)
        return [
            Candidate(
                transform_points(frame.camera_in_base, np.array(c.point_camera_m))[0],
                0.0,
                side,
                None,
                f"corner in view ({c.angle_deg:.0f} deg)",
                shortest,
                corner_group=c.group,
            )
            for c in corners[: self.task.grasp_candidates]
        ]

    def _plan(self) -> tuple[State, str] | None:
        step = self.steps[-1]
        if self.phase == "unfold" and self._grasps_left <= 0:
            step.outcome = "regrasps used up"
            return State.NOT_UNFOLDED, f"not unfolded within {self.max_regrasps} regrasps"
        q = self._q_cell()
        errors: list[str] = []
        while self._candidates:
            candidate = self._candidates.pop(0)
            for approach in approach_directions(
                candidate.point_in_base, self.config.camera.pose_in_base.xyz
            ):
                try:
                    plan = self.planner.plan(
                        self.free, GraspPose(candidate.point_in_base, approach), q
                    )
                except PlanningError as error:
                    errors.append(str(error))
                    continue
                unspreadable = self._unspreadable(candidate, plan)
                if unspreadable is not None:
                    errors.append(unspreadable)
                    continue
                step.plan, step.target = plan, candidate
                self._chosen_offset = candidate.point_in_base - self._holder_xyz()
                if self.phase == "unfold":
                    # Every grasp after the first one made while a corner is held is a regrasp.
                    self.grasps += 1
                    self.regrasps = max(self.grasps - 1, 0)
                to_grasp, self._retreat = plan.trajectory.split(3)
                for observer in self.observers:
                    observer.planned(step)
                self._execute(self.free, to_grasp, "reach")
                return State.REACH, (
                    f"{self.free} arm to {candidate.source} at "
                    f"{np.round(candidate.point_in_base, 3).tolist()} m, "
                    f"{to_grasp.duration_s:.1f} s"
                )
        last = errors[-1] if errors else "no candidate"
        if self._carried_for != self.grasps:
            self._carried_for = self.grasps
            carried = self._start_carry(step)
            if carried is not None:
                return carried
        tried_lowest = bool(step.candidates) and step.candidates[-1].handover
        if self._turned_for != step.index and not tried_lowest:
            # Out of reach on this side: turn the far side of the towel to the free arm.
            # The next step sees the towel turned and must not turn it back.
            self._turned_for = step.index + 1
            if not self._start_turn():
                return State.NOT_UNFOLDED, f"no reachable grasp, and the wrist cannot turn ({last})"
            return State.TURN, f"no target within reach (last: {last}); turning the towel"
        if self.phase == "unfold" and not tried_lowest and self._grasps_left > 0:
            # Nothing near a corner is reachable: hang the towel from its opposite corner
            # instead, so that what is hidden at the present grasp point hangs open.
            try:
                lowest = self._lowest(step)
            except PerceptionError as error:
                step.outcome = "no reachable grasp"
                return State.NOT_UNFOLDED, f"no reachable grasp, and no lowest point: {error}"
            step.candidates.append(lowest)
            self._candidates = [lowest]
            return None
        step.outcome = "no reachable grasp"
        return State.NOT_UNFOLDED, f"no reachable grasp among the candidates (last: {last})"

    def _start_carry(self, step: StepRecord) -> tuple[State, str] | None:
        """Move the towel with the holder to where the free arm can grasp one of this
        step's candidates, no lower than keeps it above the workspace's floor; None when no
        such move exists. The next step looks again from there."""
        q = self._q_cell()
        try:
            lowest_z = float(self._lowest(step).point_in_base[2])
        except PerceptionError:
            lowest_z = float(self.model.tcp_pose(q, self.holder)[2, 3])
        floor = self.config.safety.workspace.z_range_m[0]
        camera = self.config.camera.pose_in_base.xyz
        try:
            carry = plan_carry(
                self.planner,
                self.holder,
                q,
                [c.point_in_base for c in step.candidates],
                lambda point: approach_directions(point, camera),
                max_drop_m=lowest_z - floor,
            )
        except PlanningError:
            return None
        self._execute(self.holder, carry.holder_trajectory, "carry")
        self._settle_until = -1.0
        return State.CARRY, (
            f"no target within reach; carrying the towel by "
            f"{np.round(carry.offset_m, 2).tolist()} m into the {self.free} arm's reach"
        )

    def _carry(self) -> tuple[State, str] | None:
        settled, abort = self._motion_settled("carry")
        if not settled:
            return abort
        return State.CAPTURE, "towel carried into reach and settled"

    def _start_turn(self) -> bool:
        """Turn the holder's last joint (about the vertical for a downward TCP) by half a
        revolution, the way that stays nearer the middle of its range; False when neither
        way is within its limits."""
        chain = self.model.arms[self.holder]
        # A holder that drew away in a stretch takes the towel back to the hold pose too.
        start = self._holder_hold_q
        if start is None:
            start = self._q_cell()[chain.q_indices]
        options = self._wrist_at(start, (start[-1] + np.pi, start[-1] - np.pi))
        if not options:
            return False
        self._turn_wrist(min(options, key=lambda g: abs(float(g[-1]))))
        return True

    def _wrist_at(self, q_holder: FloatArray, angles: Sequence[float]) -> list[FloatArray]:
        """The holder's joints ``q_holder`` with its last joint at each of ``angles``, those
        within the joint limits."""
        chain = self.model.arms[self.holder]
        goals = []
        for angle in angles:
            goal = q_holder.copy()
            goal[-1] = angle
            if chain.within_limits(goal):
                goals.append(goal)
        return goals

    def _turn_wrist(self, goal: FloatArray) -> None:
        """The holder to ``goal``, which differs from where it is in its last joint (and,
        after drawing away in a stretch, in the hold pose it goes back to)."""
        q = self._q_cell()
        turn = float(goal[-1] - q[self.model.arms[self.holder].q_indices][-1])
        self._execute(self.holder, self.planner.plan_move(self.holder, goal, q, "turn"), "turn")
        self._holder_hold_q = None
        self._settle_until = -1.0
        # Points let go of turn with the towel, about the vertical through the holder: the
        # last joint turns about the TCP's z axis, which points down at the hold pose.
        about = turn * float(np.sign(self.model.tcp_pose(q, self.holder)[2, 2]))
        c, s = np.cos(about), np.sin(about)
        self._tried = [
            np.array([c * t[0] - s * t[1], s * t[0] + c * t[1], t[2]]) for t in self._tried
        ]

    def _turn(self) -> tuple[State, str] | None:
        settled, abort = self._motion_settled("turn")
        if not settled:
            return abort
        return State.CAPTURE, "towel turned and settled"

    def _reach(self) -> tuple[State, str] | None:
        result = self._wait(State.CLOSE, "reach")
        if result is not None and result[0] is State.CLOSE:
            self._tare = self.cell.arms[self.free].wrench().force_n
            self._grip(self.free, close=True)
        return result

    def _close(self) -> tuple[State, str] | None:
        assert self._motion is not None
        result = self._wait(State.RETREAT, "close")
        if result is not None and result[0] is State.RETREAT:
            assert self._retreat is not None
            self._execute(self.free, self._retreat, "retreat")
        return result

    def _retreat_state(self) -> tuple[State, str] | None:
        assert self._motion is not None
        return self._wait(State.CHECK, "retreat")

    def _check(self) -> tuple[State, str] | None:
        step = self.steps[-1]
        chosen = self._chosen
        assert chosen is not None
        if not self.cell.grippers[self.free].holding():
            step.outcome = "grasp missed"
            self._after_return = State.PLAN if self._candidates else State.CAPTURE
            self._start_release()
            return State.RELEASE, f"the {self.free} gripper closed on nothing: grasp missed"
        if chosen.handover:
            step.outcome = "took the lowest point"
            self._grip(self.holder, close=False)
            return State.HANDOVER, f"{self.free} holds the lowest point; {self.holder} lets go"
        state, distances, side = self._drawn(chosen, self._q_cell())
        if side is not None:
            self._side_m = side
        else:
            assert chosen.corner_distance_m is not None
            step.outcome = (
                f"grasped a point {chosen.corner_distance_m * 100:.0f} cm from the corner"
            )
        return self._start_spread(state, distances)

    def _drawn(self, chosen: Candidate, q: FloatArray) -> tuple[State, list[float], float | None]:
        """How the free arm draws the cloth it holds at ``chosen``, with the cell at ``q``:
        a believed corner is spread, any other point drawn taut; the distances to try, and
        for a spread the side length it is planned from (None for a draw taut)."""
        assert chosen.corner_distance_m is not None
        if chosen.corner_distance_m <= self.task.corner_within_m:
            # The cloth between the grippers is at least as long as the straight line:
            # spread most of that at once, then stretch slowly until it pulls taut.
            # Without a size estimate (the baseline), that line stands for the side.
            apart = self._apart(q)
            side = chosen.side_length_m or apart
            return State.SPREAD, spread_distances(apart, side), side
        assert chosen.along_m is not None
        return State.TAUT, [0.95 * chosen.along_m, 0.85 * chosen.along_m], None

    def _unspreadable(self, candidate: Candidate, plan: GraspPlan) -> str | None:
        """Why the free arm, once it holds ``candidate`` by ``plan``, could not spread it or
        draw it taut; None when it could, or when it hands the towel over instead. Checked
        before the grasp: a point grasped and let go again for want of a spread costs a
        regrasp and shows nothing."""
        if candidate.handover:
            return None
        q = plan.waypoints[-1].q
        state, distances, _ = self._drawn(candidate, q)
        came_by = [*self._came_by[self.free], *(s.start for s in plan.trajectory.segments)]
        try:
            plan_spread(self.planner, self.free, q, distances, state.value, came_by)
        except PlanningError as error:
            return f"cannot {state.value} from there: {error}"
        return None

    def _start_spread(self, state: State, distances: Sequence[float]) -> tuple[State, str]:
        try:
            trajectory, distance = plan_spread(
                self.planner,
                self.free,
                self._q_cell(),
                distances,
                state.value,
                self._came_by[self.free],
            )
        except PlanningError as error:
            self._after_return = State.CAPTURE
            self._start_release()
            return State.RELEASE, f"cannot {state.value}: {error}; release and regrasp"
        self._execute(self.free, trajectory, state.value)
        self._settle_until = -1.0
        what = "believed corner; spreading" if state is State.SPREAD else "drawing taut"
        return state, f"{what} to {distance:.2f} m"

    def _taut(self) -> tuple[State, str] | None:
        assert self._motion is not None
        result = self._wait(State.VIEW, "taut")
        if result is not None and result[0] is State.VIEW:
            self._settle_until = self.cell.clock.now() + self.task.settle_s
        return result

    def _view(self) -> tuple[State, str] | None:
        """A frame of the side drawn taut, the rest hanging free, for the report; then the
        free gripper lets go from there, so the towel falls into a new hang."""
        if self.cell.clock.now() < self._settle_until:
            return None
        frame = self._capture_frame(State.VIEW)
        if not isinstance(frame, DepthFrame):
            return frame
        self.steps[-1].taut_frame = frame
        self._after_return = State.CAPTURE
        self._start_release()
        return State.RELEASE, "side drawn taut and seen; release and regrasp"

    def _present_trajectory(self) -> ArmTrajectory:
        """The new holder to the hold pose, or beside it on its own side; pointing down,
        tilted, or level pointing back at the stand; straight there or through its home
        configuration:
        an arm that took over the towel low down may not reach the other arm's pose
        directly."""
        hold = self.config.hold.tcp_in_base.matrix
        q = self._q_cell()
        base = self.model.frame_pose(q, self.config.arms[self.holder].base_link)[:3, 3]
        camera = np.asarray(self.config.camera.pose_in_base.xyz)
        towards, lateral = view_axes(hold[:3, 3], camera)
        own_side = lateral if (base - hold[:3, 3]) @ lateral >= 0 else -lateral
        back = -towards  # the TCP pointing back at the stand, the fingers level
        failure: PlanningError | None = None
        came_by = self._came_by[self.holder]
        for via_home in (False, True):
            for shift in (0.0, 0.1, 0.2):
                for approach in (hold[:3, 2], np.array([0.0, 0.0, -1.0]) + 0.5 * own_side, back):
                    pose = GraspPose(hold[:3, 3] + shift * own_side, approach)
                    try:
                        if via_home:
                            return self.planner.plan_to_pose_via_home(
                                self.holder, pose, q, "present", came_by
                            )
                        return self.planner.plan_to_pose(self.holder, pose, q, "present")
                    except PlanningError as error:
                        failure = error
        assert failure is not None
        raise failure

    def _present(self) -> tuple[State, str] | None:
        settled, abort = self._motion_settled("present")
        if not settled:
            return abort
        if self.strategy is Strategy.TOPOLOGY:
            # A hang the cell made itself faces the camera however the grasp left it;
            # edge-on, its layers stack along the view and neither corner nor side shows.
            return self._start_scan(f"{self.holder} presents the towel at the hold pose")
        return State.CAPTURE, f"{self.holder} presents the towel at the hold pose"

    def _handover(self) -> tuple[State, str] | None:
        assert self._motion is not None
        result = self._wait(State.RETURN, "handover")
        if result is None:
            return None
        if result[0] is State.RETURN:
            self.holder, self.free = self.free, self.holder
            self._holder_hold_q = None
            self.phase = "unfold"
            self._own_hold, layers = self._layers(self.holder)
            # Points let go were kept relative to the old holder: they mean nothing now.
            self._tried = []
            self._after_return = State.PRESENT
            self._start_return()
            return State.RETURN, (
                f"{self.holder} holds a corner, {layers}; {self.free} arm goes home"
            )
        return result

    def _spread(self) -> tuple[State, str] | None:
        """The quick spread, then a settle before the stretch: the pull a quick move
        swings up is no sign of tension, so the stretch alone reads it."""
        settled, abort = self._motion_settled("spread")
        if not settled:
            return abort
        q = self._q_cell()
        self._watch = TautWatch(self._tare, self._side_m)
        try:
            trajectory, distance = plan_stretch(self.planner, self.free, q, self._side_m)
        except PlanningError as error:
            # Most often the free gripper would come too near the holder's, or leave its
            # reach: the holder drawing away stretches the side as well.
            drawn = self._holder_draws_away(q)
            if drawn is not None:
                why = f"the {self.free} arm cannot stretch ({error})"
                return State.STRETCH, f"spread; {why}; {drawn}"
            self._settle_until = self.cell.clock.now() + self.task.settle_s
            return State.VERIFY, f"spread; cannot stretch further ({error})"
        self._execute(self.free, trajectory, "stretch")
        return (
            State.STRETCH,
            f"spread; stretching towards {distance:.2f} m until the cloth pulls taut",
        )

    def _stretch(self) -> tuple[State, str] | None:
        """Poll the wrist sensor while the free arm draws away: stop where the cloth
        between the grippers pulls taut, so that the spread is the cloth's own length
        between them, however short or long the side estimate was."""
        assert self._motion is not None
        if self._motion.status is MotionStatus.RUNNING:
            pull = self._pull()
            if pull is None:
                return None
            self._motion.cancel()
            self._settle_until = self.cell.clock.now() + self.task.settle_s
            apart, along, down = pull
            return State.VERIFY, (
                f"taut {apart:.2f} m apart: the cloth pulls {along:.1f} N towards the holder, "
                f"{down:.1f} N down"
            )
        result = self._wait(State.VERIFY, "stretch")
        if result is not None and result[0] is State.VERIFY:
            q = self._q_cell()
            apart = self._apart(q)
            drawn = self._holder_draws_away(q)
            if drawn is not None:
                return State.STRETCH, (
                    f"stretched to {apart:.2f} m, the {self.free} arm's farthest, not taut; {drawn}"
                )
            self._settle_until = self.cell.clock.now() + self.task.settle_s
            return State.VERIFY, f"stretched to {apart:.2f} m, the farthest planned, not taut"
        return result

    def _holder_draws_away(self, q: FloatArray) -> str | None:
        """Start the holder on along the line from the free gripper, slowly, while the
        stretch watch reads the pull; what it does, or None when it cannot or already
        did. Its joints before are kept: the turn after a failed spread starts there."""
        if self._holder_hold_q is not None:
            return None
        further = STRETCH_FRACTIONS[0] * self._side_m - self._apart(q)
        try:
            trajectory, distance = plan_holder_stretch(self.planner, self.holder, q, further)
        except PlanningError:
            return None
        self._holder_hold_q = q[self.model.arms[self.holder].q_indices].copy()
        self._execute(self.holder, trajectory, "stretch")
        return f"the {self.holder} arm draws away by up to {distance:.2f} m"

    def _apart(self, q: FloatArray) -> float:
        tcp = self.model.tcp_pose
        return float(np.linalg.norm(tcp(q, self.free)[:3, 3] - tcp(q, self.holder)[:3, 3]))

    def _pull(self) -> tuple[float, float, float] | None:
        q = self._q_cell()
        return self._watch.update(
            self.cell.arms[self.free].wrench().force_n,
            self.model.tcp_pose(q, self.holder),
            self.model.tcp_pose(q, self.free),
        )

    def _verify(self) -> tuple[State, str] | None:
        if self.cell.clock.now() < self._settle_until:
            return None
        frame = self._capture_frame(State.VERIFY)
        if not isinstance(frame, DepthFrame):
            return frame
        q = self._q_cell()
        check = check_spread(
            frame,
            self.model.tcp_pose(q, self.holder),
            self.model.tcp_pose(q, self.free),
            self.cell.grippers[self.free].holding(),
            self._chosen.shortest_side_m if self._chosen else None,
            self.config.table,
            self._hang_m,
            lambda points: self.model.arm_distance(q, points),
        )
        step = self.steps[-1]
        step.spread, step.spread_frame = check, frame
        if check.spread:
            step.outcome = "unfolded"
            return State.DONE, f"hangs from two neighbouring corners: {check.reason}"
        step.outcome = f"not spread: {check.reason}"
        if self.strategy is Strategy.LOWEST_POINT:
            self._grip(self.holder, close=False)
            return State.HANDOVER, f"{step.outcome}; {self.holder} lets go, {self.free} holds"
        why = None
        if fold_only_at_holder(check):
            why = f"a fold hangs from the {self.holder} gripper"
        elif not self._own_hold and self._grasps_left > 0:
            # The holder read more than one layer: cloth pinched in with its corner keeps
            # the towel from opening whatever the free gripper takes, so a believed corner
            # held as one layer is the better hold to go on from, with a grasp left to
            # make from it. On development seed 3531 (scratch), a holder with a flap
            # pinched in kept it through four grasps, each of which took a corner next to
            # it alone.
            one, layers = self._layers(self.free)
            if not one:
                # A corner caught with the layer behind it would hold that layer to the end.
                step.outcome += f"; the {self.free} gripper's corner came with {layers}"
            else:
                why = (
                    f"the {self.free} gripper holds one layer at a believed corner, "
                    f"the {self.holder} more than one"
                )
        if why is not None:
            self._grip(self.holder, close=False)
            return State.HANDOVER, (
                f"{step.outcome}; {why}: {self.holder} lets go, {self.free} holds"
            )
        self._after_return = State.CAPTURE
        self._start_release()
        return State.RELEASE, f"{step.outcome}; release and regrasp"

    def _untried_first(self, candidates: list[Candidate]) -> list[Candidate]:
        """Points grasped before, that the towel fell back to, after the others: kept,
        since they may be all there is, but not tried first again and again."""
        holder = self._holder_xyz()
        return sorted(candidates, key=lambda candidate: self._was_tried(candidate, holder))

    def _was_tried(self, candidate: Candidate, holder_xyz: FloatArray) -> bool:
        offset = candidate.point_in_base - holder_xyz
        return any(np.linalg.norm(offset - t) <= TRIED_WITHIN_M for t in self._tried)

    def _holder_xyz(self) -> FloatArray:
        return self.model.tcp_pose(self._q_cell(), self.holder)[:3, 3]

    def _start_release(self) -> None:
        chosen = self._chosen
        if self.phase == "unfold" and chosen is not None and not chosen.handover:
            self._tried.append(self._chosen_offset)
        self._grip(self.free, close=False)

    def _release(self) -> tuple[State, str] | None:
        assert self._motion is not None
        result = self._wait(State.RETURN, "release")
        if result is not None and result[0] is State.RETURN:
            self._start_return()
        return result

    def _start_return(self) -> None:
        q = self._q_cell()
        trajectory = self.planner.plan_home(self.free, q, self._came_by[self.free])
        self._execute(self.free, trajectory, "return")
        self._settle_until = -1.0

    def _return(self) -> tuple[State, str] | None:
        settled, abort = self._motion_settled("return")
        if not settled:
            return abort
        if self._after_return is State.PRESENT:
            try:
                trajectory = self._present_trajectory()
            except PlanningError as error:
                return State.CAPTURE, f"cannot present at the hold pose ({error}); seen as it is"
            self._execute(self.holder, trajectory, "present")
            self._settle_until = -1.0
            return State.PRESENT, f"{self.free} arm home; {self.holder} lifts the towel"
        if self._after_return is State.CAPTURE and self.phase == "unfold":
            if self._grasps_left <= 0:
                # The last grasp is let go: a turn and a capture now could only end the
                # same way, or abort when the turned towel shows too little of itself.
                return State.NOT_UNFOLDED, (
                    f"not unfolded within {self.max_regrasps} regrasps; the last grasp let go"
                )
            if self.strategy is Strategy.TOPOLOGY and self._start_turn():
                return State.TURN, "free arm home; turning the towel to show its other face"
        return self._after_return, "free arm home, cloth settled"
