"""The validated description of a dual-arm cell, loaded from YAML.

Everything the software knows about the hardware comes from here, so the same
code drives a real cell and the simulation. Validation happens once, at load,
and every problem is reported as one line naming the key path.
"""

from __future__ import annotations

import math
import sysconfig
from pathlib import Path
from typing import Annotated, Any, Literal, get_args, get_origin

import numpy as np
import numpy.typing as npt
import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from unfold_towel.errors import ConfigError
from unfold_towel.geometry import CameraIntrinsics, HomogeneousMatrix, pose_from_xyz_rpy

ArmName = Literal["left", "right"]


def _ordered(value: tuple[float, float]) -> tuple[float, float]:
    if value[0] >= value[1]:
        raise ValueError(f"expected [min, max] with min < max, got {list(value)}")
    return value


Range = Annotated[tuple[float, float], AfterValidator(_ordered)]
"""[min, max] in metres along one axis of the base frame."""
Vec3 = tuple[float, float, float]
PositiveFloat = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Origin(_Strict):
    """A URDF-style pose: translation in metres, fixed-axis roll, pitch, yaw in radians."""

    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)

    @property
    def matrix(self) -> HomogeneousMatrix:
        return pose_from_xyz_rpy(self.xyz, self.rpy)


class RobotModelConfig(_Strict):
    """One URDF instance placed in the cell; every link and joint name gets ``prefix``."""

    urdf: str
    prefix: str = ""
    mount: Origin = Origin()


class JointLimits(_Strict):
    """Limits the planner must respect, at most the URDF's own."""

    position: tuple[float, float]
    velocity: PositiveFloat
    acceleration: PositiveFloat
    jerk: PositiveFloat

    @field_validator("position")
    @classmethod
    def _ordered(cls, value: tuple[float, float]) -> tuple[float, float]:
        low, high = value
        if not (math.isfinite(low) and math.isfinite(high)) or low >= high:
            raise ValueError(f"expected [lower, upper] with lower < upper, got [{low}, {high}]")
        return value


class GripperConfig(_Strict):
    """A parallel gripper on the flange; its TCP lies between the fingertips."""

    tcp_in_flange: Origin
    max_opening_m: PositiveFloat = 0.085
    finger_length_m: PositiveFloat = 0.045
    finger_size_m: tuple[PositiveFloat, PositiveFloat] = (0.02, 0.015)
    body_size_m: tuple[PositiveFloat, PositiveFloat, PositiveFloat] = (0.08, 0.14, 0.11)
    pinch_radius_m: PositiveFloat = 0.012
    one_layer_gap_m: PositiveFloat = 0.0035
    """Closed on cloth, the gap the fingers report is the cloth's thickness: up to this,
    one layer; wider, more (a second sheet pinched with a corner, or a fold). Set it
    between the gaps the cell's gripper reports closed on one and on two layers of its
    towels: a terry layer squeezed by a 2F-85 reads about 2 mm, two about 4."""


class ArmConfig(_Strict):
    model: str
    base_link: str
    flange_link: str
    joints: dict[str, JointLimits]
    home: list[float]
    gripper: GripperConfig

    @model_validator(mode="after")
    def _home_within_limits(self) -> ArmConfig:
        if len(self.home) != len(self.joints):
            raise ValueError(
                f"home has {len(self.home)} values, expected one per joint ({len(self.joints)})"
            )
        for value, (name, limits) in zip(self.home, self.joints.items(), strict=True):
            low, high = limits.position
            if not low <= value <= high:
                raise ValueError(
                    f"home value {value} of {name} is outside its position limits [{low}, {high}]"
                )
        return self


class RosMatrix(_Strict):
    rows: int = Field(gt=0)
    cols: int = Field(gt=0)
    data: list[float]

    @model_validator(mode="after")
    def _sized(self) -> RosMatrix:
        if len(self.data) != self.rows * self.cols:
            raise ValueError(
                f"data has {len(self.data)} values, expected rows*cols = {self.rows * self.cols}"
            )
        return self


class CameraInfo(_Strict):
    """The ROS camera_info YAML form (as written by camera_calibration_parsers)."""

    image_width: int = Field(gt=0)
    image_height: int = Field(gt=0)
    camera_name: str = "depth"
    camera_matrix: RosMatrix
    distortion_model: str = "plumb_bob"
    distortion_coefficients: RosMatrix
    rectification_matrix: RosMatrix | None = None
    projection_matrix: RosMatrix | None = None

    @field_validator("camera_matrix")
    @classmethod
    def _pinhole(cls, value: RosMatrix) -> RosMatrix:
        if (value.rows, value.cols) != (3, 3):
            raise ValueError("expected a 3x3 matrix")
        k = value.data
        if k[0] <= 0 or k[4] <= 0 or k[6:] != [0.0, 0.0, 1.0]:
            raise ValueError("expected [fx, 0, cx, 0, fy, cy, 0, 0, 1] with fx, fy > 0")
        return value

    @model_validator(mode="after")
    def _principal_point_in_image(self) -> CameraInfo:
        cx, cy = self.camera_matrix.data[2], self.camera_matrix.data[5]
        if not (0 <= cx < self.image_width and 0 <= cy < self.image_height):
            raise ValueError(
                f"principal point ({cx}, {cy}) lies outside the "
                f"{self.image_width}x{self.image_height} image"
            )
        return self

    @property
    def intrinsics(self) -> CameraIntrinsics:
        k = self.camera_matrix.data
        return CameraIntrinsics(self.image_width, self.image_height, k[0], k[4], k[2], k[5])


class DepthSensorConfig(_Strict):
    """A structured-light depth sensor (Asus Xtion / Kinect v1 class).

    Defaults follow Khoshelham and Elberink (2012): depth comes from disparity
    against a projector 7.5 cm to the right, disparity is resolved in 1/8 pixel
    steps and its noise (0.061 px at 570 px focal length) gives the published
    axial noise of 1.425e-3 z^2 metres.
    """

    baseline_m: PositiveFloat = 0.075
    disparity_noise_px: NonNegativeFloat = 0.061
    subpixel_steps: int = Field(default=8, gt=0)
    min_range_m: PositiveFloat = 0.5
    max_range_m: PositiveFloat = 3.5
    max_incidence_deg: float = Field(default=75.0, gt=0.0, le=90.0)
    """Beyond this angle between ray and surface normal the speckle is lost."""
    edge_jump_m: PositiveFloat = 0.03
    """A neighbour this much farther or nearer marks a pixel as on a depth discontinuity."""
    edge_dropout_probability: float = Field(default=0.5, ge=0.0, le=1.0)
    edge_flying_probability: float = Field(default=0.1, ge=0.0, le=1.0)
    """Of the discontinuity pixels not dropped, those returned at a depth between both sides."""

    @model_validator(mode="after")
    def _range_ordered(self) -> DepthSensorConfig:
        if self.min_range_m >= self.max_range_m:
            raise ValueError("min_range_m must be below max_range_m")
        return self


class CameraConfig(_Strict):
    frame_id: str = "camera_depth_optical_frame"
    pose_in_base: Origin
    camera_info: CameraInfo
    sensor: DepthSensorConfig = DepthSensorConfig()


class HoldConfig(_Strict):
    """Where gripper A presents the hanging towel to the camera."""

    arm: ArmName
    tcp_in_base: Origin


class TableConfig(_Strict):
    """The table top: a horizontal rectangle at ``height_m``, solid down to the floor."""

    height_m: NonNegativeFloat
    x_range_m: Range
    y_range_m: Range

    def near(
        self, points_in_base: npt.NDArray[np.float64], margin_m: float
    ) -> npt.NDArray[np.bool_]:
        """Which of the (n, 3) points lie in the table's box or within ``margin_m`` of it:
        what a camera sees there is the table, however the depth noise scatters it."""
        (x0, x1), (y0, y1), m = self.x_range_m, self.y_range_m, margin_m
        p = points_in_base
        result: npt.NDArray[np.bool_] = (
            (p[:, 0] >= x0 - m)
            & (p[:, 0] <= x1 + m)
            & (p[:, 1] >= y0 - m)
            & (p[:, 1] <= y1 + m)
            & (p[:, 2] <= self.height_m + m)
        )
        return result


class PlanningConfig(_Strict):
    min_arm_distance_m: NonNegativeFloat = 0.04
    min_table_distance_m: NonNegativeFloat = 0.02
    min_self_distance_m: NonNegativeFloat = 0.01
    approach_distance_m: PositiveFloat = 0.12
    pregrasp_distance_m: PositiveFloat = 0.04
    retreat_distance_m: PositiveFloat = 0.10
    grasp_speed_scale: Annotated[float, Field(gt=0.0, le=1.0)] = 0.3
    roll_tolerance_rad: Annotated[float, Field(ge=0.0, le=math.pi)] = math.pi
    ik_position_tolerance_m: PositiveFloat = 0.001
    ik_angle_tolerance_rad: PositiveFloat = math.radians(1.0)
    ik_max_iterations: int = Field(default=200, gt=0)
    ik_restarts: int = Field(default=16, ge=0)
    collision_step_m: PositiveFloat = 0.03


class WorkspaceConfig(_Strict):
    """The box in the base frame that every TCP must stay inside, on every trajectory."""

    x_range_m: Range
    y_range_m: Range
    z_range_m: Range


class SafetyConfig(_Strict):
    workspace: WorkspaceConfig
    start_tolerance_rad: PositiveFloat = 1e-3
    """How far a trajectory's first point may lie from the arm's measured position."""
    limit_tolerance: Annotated[float, Field(ge=0.0, lt=0.5)] = 0.01
    """Relative slack on velocity, acceleration and jerk limits for sampling error."""


class TaskConfig(_Strict):
    """How patient the unfolding task is with each state, and how often it retries."""

    capture_timeout_s: PositiveFloat = 2.0
    capture_retries: int = Field(default=2, ge=0)
    motion_timeout_margin_s: PositiveFloat = 2.0
    """A motion may take this much longer than planned before it counts as stuck."""
    gripper_timeout_s: PositiveFloat = 2.0
    settle_s: NonNegativeFloat = 2.5
    """Wait after a grasp or a release before the next capture, for the cloth to come to rest."""
    max_regrasps: int = Field(default=3, ge=0)
    grasp_candidates: int = Field(default=6, gt=0)
    corner_within_m: PositiveFloat = 0.04
    """A grasp this close to a corner on the unfolded towel counts as the corner."""
    acquire_corner: bool = False
    """The towel arrives held at any point: first take its lowest point (a corner) with
    the free arm and let the other go. Off when the towel is handed over by a corner."""


FaultKind = Literal["camera_timeout", "empty_frame", "grasp_miss", "slip", "arm_stop"]


class FaultConfig(_Strict):
    """A fault the simulation injects: the ``at``-th occurrence of its event fails, ``count``
    times in a row. Events: captures for camera faults; closes of ``arm``'s gripper (any
    when absent) for ``grasp_miss``; ``arm``'s trajectories for ``arm_stop``; any arm's
    trajectories for ``slip``, halfway through which ``arm``'s gripper (the holding one
    when absent) lets the towel go."""

    kind: FaultKind
    at: int = Field(default=1, gt=0)
    count: int = Field(default=1, gt=0)
    arm: ArmName | None = None


class SimConfig(_Strict):
    """The simulated world behind ``backend: sim``: the towel, how it arrives, faults."""

    towel_spacing_m: PositiveFloat = 0.03
    towel_size_m: tuple[PositiveFloat, PositiveFloat] | None = None
    """Width and height; random (0.3 to 0.9 m sides) from the seed when absent."""
    start: Literal["corner", "random_point"] = "corner"
    style: Literal["random", "clean", "pinched_fold", "flap_behind"] = "random"
    """How a corner start hangs: with cloth pinched in beside the corner or a flap
    tucked behind, or clean; random from the seed by default."""
    faults: list[FaultConfig] = []


class URArmDevice(_Strict):
    """A UR arm's controller, reached over RTDE (port 30004) and its dashboard (29999)."""

    host: str
    frequency_hz: PositiveFloat = 500.0
    """The controller's servo rate: 500 Hz on e-Series, 125 Hz on CB3."""
    lookahead_s: Annotated[float, Field(ge=0.03, le=0.2)] = 0.1
    gain: Annotated[float, Field(ge=100.0, le=2000.0)] = 300.0
    connect_timeout_s: PositiveFloat = 5.0


ROBOTIQ_STROKE_M = 0.085
"""The 2F-85's finger gap fully open (POS 0)."""
ROBOTIQ_TOUCHING_COUNT = 230
"""The 2F-85's POS with its fingertips touching."""


class RobotiqDevice(_Strict):
    """A Robotiq 2F-85-class gripper through its URCap's socket on the arm's controller."""

    host: str
    port: int = Field(default=63352, gt=0, lt=65536)
    speed: int = Field(default=255, ge=0, le=255)
    force: int = Field(default=100, ge=0, le=255)
    connect_timeout_s: PositiveFloat = 3.0
    stroke_m: PositiveFloat = ROBOTIQ_STROKE_M
    """The finger gap fully open (POS 0)."""
    touching_count: int = Field(default=ROBOTIQ_TOUCHING_COUNT, gt=0, le=255)
    """POS read with the fingertips touching: close on nothing and read it."""


class CameraDevice(_Strict):
    """The depth camera: an Intel RealSense (pyrealsense2) or an OpenNI2 sensor (Asus
    Xtion, PrimeSense). Its intrinsics come from the device; its pose from
    ``camera.pose_in_base`` (the hand-eye result)."""

    driver: Literal["realsense", "openni"]
    serial: str | None = None
    """RealSense serial number, or OpenNI device URI; None: the first one found."""
    width: int = Field(default=640, gt=0)
    height: int = Field(default=480, gt=0)
    fps: int = Field(default=30, gt=0)


class DevicesConfig(_Strict):
    """Where the real cell's devices are: one controller per arm, one gripper per arm,
    the camera."""

    arms: dict[ArmName, URArmDevice]
    grippers: dict[ArmName, RobotiqDevice]
    camera: CameraDevice

    @model_validator(mode="after")
    def _both(self) -> DevicesConfig:
        for role in ("arms", "grippers"):
            if set(getattr(self, role)) != {"left", "right"}:
                raise ValueError(f"{role}: expected 'left' and 'right'")
        return self


class CellConfig(_Strict):
    name: str
    base_frame: str = "world"
    backend: Literal["sim", "real"]
    models: dict[str, RobotModelConfig]
    arms: dict[ArmName, ArmConfig]
    camera: CameraConfig
    hold: HoldConfig
    table: TableConfig
    planning: PlanningConfig = PlanningConfig()
    safety: SafetyConfig
    task: TaskConfig = TaskConfig()
    sim: SimConfig = SimConfig()
    devices: DevicesConfig | None = None
    """The real cell's devices; required by ``backend: real``."""

    @model_validator(mode="after")
    def _references(self) -> CellConfig:
        if self.backend == "real" and self.devices is None:
            raise ValueError("backend 'real' needs a 'devices' section (arms, grippers, camera)")
        if set(self.arms) != {"left", "right"}:
            raise ValueError(
                f"expected exactly the arms 'left' and 'right', got {sorted(self.arms)}"
            )
        for name, arm in self.arms.items():
            if arm.model not in self.models:
                raise ValueError(
                    f"arms.{name}.model '{arm.model}' is not one of the models: "
                    f"{sorted(self.models)}"
                )
        return self

    @classmethod
    def from_yaml(cls, path: str | Path) -> CellConfig:
        """Load and validate; every failure is a :class:`ConfigError` naming the key path."""
        return load_cell(path)


def package_dirs() -> list[Path]:
    """Folders that ``package://`` URIs resolve against: example-robot-data's share folder."""
    share = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share"
    return [share] if share.is_dir() else []


def resolve_uri(uri: str, relative_to: Path) -> Path:
    """A ``package://`` URI or a path relative to ``relative_to`` as an absolute path."""
    if uri.startswith("package://"):
        tail = uri.removeprefix("package://")
        for folder in package_dirs():
            candidate = folder / tail
            if candidate.exists():
                return candidate
        return (package_dirs() or [Path("<no package dir>")])[0] / tail
    if uri.startswith("file://"):
        uri = uri.removeprefix("file://")
    path = Path(uri)
    return path if path.is_absolute() else (relative_to / path).resolve()


def load_cell(path: str | Path) -> CellConfig:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ConfigError("", f"cannot read config file {path}: {error.strerror}") from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError("", f"{path} is not valid YAML{where}") from None
    if not isinstance(raw, dict):
        raise ConfigError("", f"{path} must hold a mapping of keys, got {type(raw).__name__}")
    try:
        config = CellConfig.model_validate(raw)
    except ValidationError as error:
        raise _first_error(error) from None
    models = {}
    for name, model in config.models.items():
        urdf = resolve_uri(model.urdf, path.parent)
        if not urdf.is_file():
            raise ConfigError(
                f"models.{name}.urdf",
                f"URDF not found: {urdf} (expected a file "
                "path relative to the config, or package://example-robot-data/...)",
            )
        models[name] = model.model_copy(update={"urdf": str(urdf)})
    return config.model_copy(update={"models": models})


def _first_error(error: ValidationError) -> ConfigError:
    detail = error.errors(include_url=False)[0]
    loc = tuple(detail["loc"])
    key_path = ".".join(str(part) for part in loc)
    if detail["type"] == "extra_forbidden":
        valid = _valid_keys(CellConfig, loc[:-1])
        hint = f"; valid keys here: {', '.join(valid)}" if valid else ""
        return ConfigError(key_path, f"unknown key{hint}")
    if detail["type"] == "missing":
        return ConfigError(key_path, "required key is missing")
    message = str(detail["msg"]).removeprefix("Value error, ")
    if "input" in detail and detail["type"] not in ("value_error", "assertion_error"):
        message += f" (got {detail['input']!r})"
    return ConfigError(key_path, message)


def _valid_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    """The keys a model accepts at ``loc``, for an 'unknown key' hint."""
    annotation: Any = model
    for part in loc:
        annotation = _unwrap(annotation)
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            field = annotation.model_fields.get(str(part))
            if field is None:
                return []
            annotation = field.annotation
        elif get_origin(annotation) in (dict, list, tuple):
            annotation = get_args(annotation)[-1]
        else:
            return []
    annotation = _unwrap(annotation)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return list(annotation.model_fields)
    return []


def _unwrap(annotation: Any) -> Any:
    """Optional[X] -> X, so that nested models are found behind ``| None``."""
    args = [arg for arg in get_args(annotation) if arg is not type(None)]
    if get_origin(annotation) not in (dict, list, tuple) and len(args) == 1:
        return args[0]
    return annotation
