"""The sim backend: the hardware interface on the simulated world.

Arms are kinematic: they follow their trajectories at 1 kHz, and every
physics step (4 ms) moves each gripper's mocap body to the TCP that forward
kinematics gives for the arm's joints, so the towel moves with the grippers.
Grippers pinch the cloth between their fingers when they close and let it go
when they open; the camera renders the towel and the grippers through the
sensor model. Faults from the config's ``sim.faults`` are injected here, at
the device, so the task meets them as it would on a cell.

What the pipeline may read stops at the :class:`~unfold_towel.robots.interface`
protocols; :meth:`SimWorld.judge` is ground truth, for benchmarks and tests.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from unfold_towel.arms.model import CellModel
from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.configs.cell import ArmName, CellConfig, FaultConfig, FaultKind
from unfold_towel.errors import HardwareError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import JointConfiguration
from unfold_towel.robots.interface import Arm, Cell, Gripper, JointState, MotionStatus, Wrench
from unfold_towel.robots.safety import GuardedArm
from unfold_towel.robots.sim.cloth import TIMESTEP_S, ClothWorld
from unfold_towel.robots.sim.depth_camera import capture
from unfold_towel.robots.sim.finger_gap import gap_reading, layers_held
from unfold_towel.robots.sim.hanging import Hanging, HangStyle, hang_from_point, hang_towel
from unfold_towel.robots.sim.physics_source import cell_view, seen_corners
from unfold_towel.robots.sim.towel import TowelSpec
from unfold_towel.robots.sim.truth import CORNER_NAMES, CornerTruth
from unfold_towel.robots.sim.wrist_sensor import WristSensors

ARM_RATE_HZ = 1000.0
GRIPPER_S = 0.4
"""How long the fingers take to open or close."""
NEIGHBOUR_WITHIN_M = 0.05
"""A gripper holds a corner when it pinches cloth this close to it on the towel."""
SPREAD_FRACTION = 0.8
"""Two held neighbouring corners count as spread when this far apart, as a fraction of
the side between them."""
OPEN_FRACTION = 0.7
"""A towel spread between two corners hangs open when its other corners are this far
below the grippers, as a fraction of the other side's length."""


@dataclass
class SimMotion:
    """A motion in simulated time: it ends when the world's clock passes its end."""

    world: SimWorld
    status: MotionStatus = MotionStatus.RUNNING
    message: str = ""

    def wait(self, timeout_s: float) -> MotionStatus:
        """Let simulated time pass until the motion ends or ``timeout_s`` has gone by."""
        end = self.world.time_s + timeout_s
        while self.status is MotionStatus.RUNNING and self.world.time_s < end:
            self.world.advance(min(0.01, end - self.world.time_s))
        return self.status

    def cancel(self) -> None:
        if self.status is MotionStatus.RUNNING:
            self.status = MotionStatus.CANCELLED
            self.message = "cancelled"


@dataclass
class _Following:
    """An arm following a trajectory since ``start_s``, and what will go wrong on the way."""

    trajectory: ArmTrajectory
    start_s: float
    motion: SimMotion
    stops_midway: bool
    slips: ArmName | None
    """The gripper that lets the towel go halfway, if any."""


@dataclass(frozen=True)
class Judgement:
    """What really happened, from the simulation's ground truth."""

    corners_held: dict[str, str | None]
    """Per arm, the towel corner ("held", "neighbour_a", ...) its gripper pinches, if any."""
    corner_distance_m: dict[str, float | None]
    """Per arm, how far on the towel the cloth its gripper pinches comes to the nearest
    corner (None with nothing pinched): a grasp a few centimetres beyond NEIGHBOUR_WITHIN_M
    is a near miss, which a spread towel can hide."""
    neighbours_held: bool
    """Two neighbouring corners held, at least SPREAD_FRACTION of their side apart."""
    unfolded: bool
    """That, and the towel hangs open below them: both other corners at least
    OPEN_FRACTION of the other side below the grippers. Holding the right corners is not
    enough: a fold pinched in with a corner, or a towel twisted about the line between
    the grippers, keeps it bunched up."""
    on_floor: bool
    sheets_held: dict[str, int]
    """Per arm, how many separate sheets of cloth its gripper pinches: a corner caught
    together with a layer lying behind it counts two, and that layer keeps the towel
    bunched up however far the grippers spread it."""


_EVENT: dict[FaultKind, str] = {
    "camera_timeout": "capture",
    "empty_frame": "capture",
    "grasp_miss": "close",
    "slip": "motion",
    "arm_stop": "trajectory",
}
"""The device event each fault strikes: the ``at``-th one of them (of its arm, if given;
``motion`` counts every arm's trajectories, and the gripper of the fault's arm, by default
the holding one, lets go halfway through)."""


class _Faults:
    def __init__(self, faults: list[FaultConfig]) -> None:
        self._faults = faults
        self._counts: Counter[tuple[str, ArmName | None]] = Counter()

    def strike(self, event: str, arm: ArmName | None = None) -> dict[FaultKind, FaultConfig]:
        """Count one ``event`` (of ``arm``) and return the faults that strike it."""
        for key in {(event, None), (event, arm)}:
            self._counts[key] += 1
        return {
            fault.kind: fault
            for fault in self._faults
            if _EVENT[fault.kind] == event
            and (fault.arm is None or fault.arm == arm or event == "motion")
            and fault.at
            <= self._counts[(event, None if event == "motion" else fault.arm)]
            < fault.at + fault.count
        }


class SimWorld:
    """The towel, two kinematic arms with grippers, the camera, and one clock."""

    def __init__(
        self, config: CellConfig, cell: CellModel, q_start: JointConfiguration, seed: int
    ) -> None:
        self.config = config
        self.cell = cell
        self.rng = np.random.default_rng(seed)
        sim = config.sim
        if sim.towel_size_m is None:
            towel = TowelSpec.random(self.rng, sim.towel_spacing_m)
        else:
            towel = TowelSpec(*sim.towel_size_m, spacing_m=sim.towel_spacing_m)
        hold = config.hold
        self.cloth = ClothWorld(
            towel, list(config.arms), config.arms[hold.arm].gripper.pinch_radius_m
        )
        self.q = np.asarray(q_start, dtype=np.float64).copy()
        self.qd = np.zeros_like(self.q)
        self._motions: dict[ArmName, _Following] = {}
        self._grippers: dict[ArmName, tuple[float, SimMotion, bool]] = {}
        self._ticks = 0
        self.faults = _Faults(sim.faults)
        self.sensors = WristSensors(tuple(config.arms), seed)
        self._gap_rng = np.random.default_rng((seed, 0x6A))
        """The finger position's own stream, as the wrist sensors have theirs."""
        self._place_grippers()
        hold_pose = cell.tcp_pose(self.q, hold.arm)
        camera_in_base = config.camera.pose_in_base.matrix
        if sim.start == "corner":
            style = HangStyle.random(self.rng) if sim.style == "random" else HangStyle(sim.style)
            self.hanging: Hanging = hang_towel(
                self.cloth, hold.arm, hold_pose, camera_in_base, self.rng, style
            )
        else:
            self.hanging = hang_from_point(
                self.cloth, hold.arm, hold_pose, camera_in_base, self.rng
            )
        self._turn_wrist(hold.arm, self.hanging.turn_rad)
        self._place_grippers()
        self._gaps: dict[ArmName, float] = {
            arm: config.arms[arm].gripper.max_opening_m for arm in config.arms
        }
        self._gaps[hold.arm] = self._closed_gap(hold.arm)
        self.towel_ab = towel.towel_coordinates(self.cloth.grid_uv, self.hanging.held)

    def _turn_wrist(self, arm: ArmName, angle_rad: float) -> None:
        """Turn the last joint so forward kinematics matches the towel's turn about the
        vertical: the hang turned the gripper with the towel, as a wrist turn would."""
        chain = self.cell.arms[arm]
        goal = self.cloth.gripper_pose(arm)[:3, :3]
        last = int(chain.q_indices[-1])
        options: list[tuple[float, JointConfiguration]] = []
        for sign in (1.0, -1.0):
            q = self.q.copy()
            q[last] += sign * angle_rad
            options.append((float(np.linalg.norm(self.cell.tcp_pose(q, arm)[:3, :3] - goal)), q))
        mismatch, q = min(options, key=lambda option: option[0])
        if mismatch > 0.05 or not chain.within_limits(q[chain.q_indices]):
            raise HardwareError(f"{arm} wrist cannot turn the towel by {angle_rad:.2f} rad")
        self.q = q

    # --- time ------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        return self._ticks / ARM_RATE_HZ

    def advance(self, duration_s: float) -> None:
        """Arms at 1 kHz; the cloth steps whenever a physics step of time has passed."""
        per_step = round(TIMESTEP_S * ARM_RATE_HZ)
        for _ in range(max(1, round(duration_s * ARM_RATE_HZ))):
            self._ticks += 1
            self._update_arms()
            self._update_grippers()
            if self._ticks % per_step == 0:
                self._place_grippers()
                self.cloth.step(TIMESTEP_S)

    def _update_arms(self) -> None:
        now = self.time_s
        for arm, following in list(self._motions.items()):
            chain = self.cell.arms[arm]
            trajectory, motion = following.trajectory, following.motion
            elapsed = now - following.start_s
            if motion.status is not MotionStatus.RUNNING:  # cancelled
                self.qd[chain.q_indices] = 0.0
                del self._motions[arm]
                continue
            halfway = elapsed >= trajectory.duration_s / 2
            if following.stops_midway and halfway:
                self.qd[chain.q_indices] = 0.0
                motion.status = MotionStatus.FAULTED
                motion.message = f"{arm} arm: protective stop midway through the trajectory"
                del self._motions[arm]
                continue
            if following.slips is not None and halfway:
                self.cloth.open(following.slips)
                self._gaps[following.slips] = 0.0  # the fingers close on what slipped out
                following.slips = None
            q, qd = trajectory.at_time(elapsed)
            self.q[chain.q_indices] = q
            self.qd[chain.q_indices] = qd
            if elapsed >= trajectory.duration_s:
                self.qd[chain.q_indices] = 0.0
                motion.status = MotionStatus.SUCCEEDED
                del self._motions[arm]

    def _update_grippers(self) -> None:
        now = self.time_s
        for arm, (end, motion, closing) in list(self._grippers.items()):
            if now < end:
                continue
            if (
                closing
                and motion.status is MotionStatus.RUNNING
                and "grasp_miss" not in self.faults.strike("close", arm)
            ):
                self.cloth.close(arm)  # a missed grasp closes on air
            if motion.status is MotionStatus.RUNNING:
                self._gaps[arm] = (
                    self._closed_gap(arm)
                    if closing
                    else self.config.arms[arm].gripper.max_opening_m
                )
                motion.status = MotionStatus.SUCCEEDED
            del self._grippers[arm]

    def _place_grippers(self) -> None:
        for arm in self.config.arms:
            self.cloth.set_gripper_pose(arm, self.cell.tcp_pose(self.q, arm))

    # --- devices -----------------------------------------------------------------

    def joint_state(self, arm: ArmName) -> JointState:
        chain = self.cell.arms[arm]
        return JointState(
            self.q[chain.q_indices].copy(), self.qd[chain.q_indices].copy(), self.time_s
        )

    def wrench(self, arm: ArmName) -> Wrench:
        return self.sensors.read(arm, *self.cloth.load(arm), self.time_s)

    def execute(self, arm: ArmName, trajectory: ArmTrajectory) -> SimMotion:
        if arm in self._motions:
            raise HardwareError(f"{arm} arm is already executing a trajectory")
        motion = SimMotion(self)
        stop = "arm_stop" in self.faults.strike("trajectory", arm)
        slipping = self.faults.strike("motion").get("slip")
        slip = None if slipping is None else slipping.arm or self.config.hold.arm
        self._motions[arm] = _Following(trajectory, self.time_s, motion, stop, slip)
        return motion

    def stop(self, arm: ArmName) -> None:
        following = self._motions.pop(arm, None)
        if following is not None:
            following.motion.cancel()
        self.qd[self.cell.arms[arm].q_indices] = 0.0

    def gripper(self, arm: ArmName, closing: bool) -> SimMotion:
        motion = SimMotion(self)
        if not closing:
            self.cloth.open(arm)
        self._grippers[arm] = (self.time_s + GRIPPER_S, motion, closing)
        return motion

    def holding(self, arm: ArmName) -> bool:
        return len(self.cloth.pinched(arm)) > 0

    def opening(self, arm: ArmName) -> float:
        return self._gaps[arm]

    def _closed_gap(self, arm: ArmName) -> float:
        return gap_reading(layers_held(self.cloth, self.cloth.pinched(arm)), self._gap_rng)

    def capture(self, timeout_s: float) -> DepthFrame:
        faults = self.faults.strike("capture")
        if "camera_timeout" in faults:
            self.advance(timeout_s)
            raise HardwareError(f"depth camera: no frame within {timeout_s:.1f} s")
        view = cell_view(self.cloth, self.config, self.hanging.held)
        frame = capture(view, self.config.camera, self.rng, self.time_s)
        if "empty_frame" in faults:
            frame = DepthFrame(
                np.zeros_like(frame.depth_m),
                frame.intrinsics,
                frame.camera_in_base,
                frame.frame_id,
                frame.stamp_s,
            )
        self.advance(1.0 / 30.0)
        return frame

    # --- ground truth, for judging only ----------------------------------------

    def corners_seen(self) -> tuple[CornerTruth, ...]:
        """The four corners (CORNER_NAMES, named from the corner handed over) with their
        visibility in the camera's noise-free view now: for judging only, like
        :meth:`judge`."""
        held = self.hanging.held
        view = cell_view(self.cloth, self.config, held)
        return seen_corners(self.cloth, self.config, held, view.towel_ab)

    def nearest_vertex(self, point_in_base: np.ndarray) -> int:
        """The cloth vertex nearest ``point_in_base``: for judging only."""
        return int(np.argmin(np.linalg.norm(self.cloth.vertices() - point_in_base, axis=1)))

    def from_neighbours_m(self, held: str | None, vertices: npt.ArrayLike) -> float | None:
        """On the unfolded towel, how near ``vertices`` come to a corner next to ``held``
        (CORNER_NAMES); None when no corner is held or no vertex given. Splits a grasp
        that missed its corner into one aimed wrong and one that caught other cloth than
        it aimed at: for judging only."""
        index = np.asarray(vertices, dtype=np.int64).reshape(-1)
        if held is None or not len(index):
            return None
        k = CORNER_NAMES.index(held)
        corners = _corners_ab(self.cloth.towel)[[k ^ 1, k ^ 2]]
        ab = self.towel_ab[index]
        return float(np.linalg.norm(ab[:, None, :] - corners[None], axis=2).min())

    def judge(self) -> Judgement:
        towel = self.cloth.towel
        size = np.array([towel.width_m, towel.height_m])
        corners_ab = _corners_ab(towel)
        held: dict[str, str | None] = {}
        nearest: dict[str, float | None] = {}
        sheets: dict[str, int] = {}
        for arm in self.config.arms:
            pinched = self.cloth.pinched(arm)
            held[arm] = nearest[arm] = None
            sheets[arm] = len(self.cloth.sheets(pinched))
            if len(pinched):
                distance = np.linalg.norm(
                    self.towel_ab[pinched][:, None, :] - corners_ab[None], axis=2
                ).min(axis=0)
                k = int(np.argmin(distance))
                nearest[arm] = float(distance[k])
                held[arm] = CORNER_NAMES[k] if distance[k] <= NEIGHBOUR_WITHIN_M else None
        spread = hangs_open = False
        left, right = held.get("left"), held.get("right")
        vertices = self.cloth.vertices()
        if left is not None and right is not None and neighbouring(left, right):
            a, b = CORNER_NAMES.index(left), CORNER_NAMES.index(right)
            side, other = (size[0], size[1]) if (a ^ b) == 1 else (size[1], size[0])
            tcps = [self.cell.tcp_pose(self.q, arm)[:3, 3] for arm in ("left", "right")]
            spread = bool(np.linalg.norm(tcps[0] - tcps[1]) >= SPREAD_FRACTION * side)
            free_corners = [k for k in range(4) if k not in (a, b)]
            corner_vertices = [
                int(np.argmin(np.linalg.norm(self.towel_ab - corners_ab[k], axis=1)))
                for k in free_corners
            ]
            line_z = (tcps[0][2] + tcps[1][2]) / 2
            drops = line_z - vertices[corner_vertices, 2]
            hangs_open = bool(np.all(drops >= OPEN_FRACTION * other))
        on_floor = not any(self.holding(arm) for arm in self.config.arms) or bool(
            vertices[:, 2].max() < 0.05
        )
        return Judgement(held, nearest, spread, spread and hangs_open, on_floor, sheets)


def _corners_ab(towel: TowelSpec) -> np.ndarray:
    """The towel's corners in its own coordinates, in CORNER_NAMES order."""
    w, h = towel.width_m, towel.height_m
    return np.array([[0.0, 0.0], [w, 0.0], [0.0, h], [w, h]])


def neighbouring(a: str | None, b: str | None) -> bool:
    """Whether corners named as in CORNER_NAMES share a side: their indices differ in one bit."""
    if a is None or b is None:
        return False
    return bin(CORNER_NAMES.index(a) ^ CORNER_NAMES.index(b)).count("1") == 1


class SimArm:
    def __init__(self, world: SimWorld, name: ArmName) -> None:
        self.world = world
        self.name: ArmName = name

    def joint_state(self) -> JointState:
        return self.world.joint_state(self.name)

    def wrench(self) -> Wrench:
        return self.world.wrench(self.name)

    def execute(self, trajectory: ArmTrajectory) -> SimMotion:
        return self.world.execute(self.name, trajectory)

    def stop(self) -> None:
        self.world.stop(self.name)


class SimGripper:
    def __init__(self, world: SimWorld, name: ArmName) -> None:
        self.world = world
        self.name: ArmName = name

    def open(self) -> SimMotion:
        return self.world.gripper(self.name, closing=False)

    def close(self) -> SimMotion:
        return self.world.gripper(self.name, closing=True)

    def holding(self) -> bool:
        return self.world.holding(self.name)

    def opening_m(self) -> float:
        return self.world.opening(self.name)


class SimCamera:
    def __init__(self, world: SimWorld) -> None:
        self.world = world

    def capture(self, timeout_s: float) -> DepthFrame:
        return self.world.capture(timeout_s)


class SimClock:
    def __init__(self, world: SimWorld) -> None:
        self.world = world

    def now(self) -> float:
        return self.world.time_s

    def sleep(self, duration_s: float) -> None:
        self.world.advance(duration_s)


def sim_cell(world: SimWorld) -> Cell:
    """The world's devices behind the interface, each arm behind the safety layer."""
    safety = world.config.safety
    arms: dict[ArmName, Arm] = {
        name: GuardedArm(SimArm(world, name), world.cell, safety) for name in ("left", "right")
    }
    grippers: dict[ArmName, Gripper] = {name: SimGripper(world, name) for name in ("left", "right")}
    return Cell(
        arms,
        grippers,
        SimCamera(world),
        SimClock(world),
        backend="sim",
        display_cloth=lambda: (world.cloth.vertices(), world.cloth.faces),
    )
