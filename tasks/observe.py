"""What the task tells whoever watches it: the progress line, the meshcat preview.

Watching never steers: an observer is called after the task has decided, and
before a trajectory is sent, so a preview can show a motion before it happens.
"""

from __future__ import annotations

from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.configs.cell import ArmName
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray
from unfold_towel.tasks.records import StepRecord
from unfold_towel.tasks.states import Transition


class TaskObserver:
    """Each hook does nothing unless a subclass overrides it."""

    def transition(self, transition: Transition) -> None:
        """The machine moved from one state to the next."""

    def captured(self, frame: DepthFrame) -> None:
        """A frame came in (a step's, a taut side's or a spread check's)."""

    def inferred(self, step: StepRecord) -> None:
        """The step's inference (when topology ran) and grasp candidates are known."""

    def planned(self, step: StepRecord) -> None:
        """The step's grasp is planned: ``step.plan`` holds the target and its approach."""

    def commanding(self, arm: ArmName, trajectory: ArmTrajectory, what: str) -> None:
        """``trajectory`` is about to be sent to ``arm``."""

    def tick(self, q_cell: FloatArray, time_s: float) -> None:
        """The cell's joints at ``time_s``, once per turn of the loop."""
