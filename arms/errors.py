"""Planning errors; each carries the numbers that explain it."""

from __future__ import annotations

from unfold_towel.errors import UnfoldTowelError


class PlanningError(UnfoldTowelError):
    """No safe motion exists for what was asked."""


class UnreachableError(PlanningError):
    """IK found no configuration within tolerance; carries the best residual it reached."""

    def __init__(self, what: str, position_error_m: float, angle_error_rad: float) -> None:
        self.position_error_m = position_error_m
        self.angle_error_rad = angle_error_rad
        super().__init__(
            f"{what} is unreachable: best residual {position_error_m * 1000:.1f} mm, "
            f"{angle_error_rad * 180 / 3.141592653589793:.1f} deg"
        )


class CollisionError(PlanningError):
    """A configuration or trajectory sample comes closer than the allowed clearance."""

    def __init__(self, what: str, first: str, second: str, time_s: float | None = None) -> None:
        self.pair = (first, second)
        self.time_s = time_s
        when = f" at t = {time_s:.3f} s" if time_s is not None else ""
        super().__init__(f"{what} collides{when}: {first} within clearance of {second}")


class LimitError(PlanningError):
    """A configuration lies outside the joint limits of the cell."""


class WorkspaceError(PlanningError):
    """A trajectory would take a TCP out of the cell's workspace box."""
