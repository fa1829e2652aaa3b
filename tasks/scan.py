"""Which of the holder's still views of a new hang to unfold from.

After a handover the holder turns the towel through a few wrist angles. The
free arm's first candidate in the frame unfolded from is nearly always
perception's likeliest corner in view (``perception/corners.py``), and how
corner-like that is differs between views of one hang: a tip over a layer
lies at a corner far more often than a square vertex over background, and
that far more often than any other vertex (8 of 11, 11 of 53 and 7 of 224 within
5 cm of a neighbouring corner, in 50 frames recorded from development seeds
2332-2351, scratch). So the view whose likeliest corner
is the most corner-like is unfolded from; the width breaks ties.
On 20 development hangs after a handover (seeds 2352-2393, scratch recordings
of the three scan views, scored by ground truth), the likeliest corner lay
within 5 cm of a neighbouring corner in 14 of the views this picks, in 9 of
the widest views, and in 8 of the frames then inferred from by the rule before
(the widest face or its mirror).
"""

from __future__ import annotations

from dataclasses import dataclass

from unfold_towel.errors import PerceptionError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.corners import GROUPS
from unfold_towel.perception.extent import visible_area_m2
from unfold_towel.perception.segmentation import BoolImage
from unfold_towel.tasks.infer import perceive


@dataclass(frozen=True)
class ScanView:
    wrist_rad: float
    """The holder's last joint at this view."""
    corner_group: str | None
    """The group (``perception.corners.GROUPS``) of the likeliest corner in view; None
    with no corner in view, or no towel perceived."""
    area_m2: float

    def rank(self) -> tuple[int, float]:
        """Lowest first: the most corner-like likeliest corner, then the widest."""
        group = len(GROUPS) if self.corner_group is None else GROUPS.index(self.corner_group)
        return group, -self.area_m2

    def describe(self) -> str:
        corner = self.corner_group.replace("_", " ") if self.corner_group else "no corner"
        return f"{self.area_m2:.3f} m^2 of towel, likeliest corner {corner}"


def scan_view(
    frame: DepthFrame,
    wrist_rad: float,
    grasp_pixel: tuple[float, float],
    grasp_point: FloatArray | None,
    mask: BoolImage | None,
) -> ScanView:
    """``mask``: the towel in ``frame`` as the stillness check segmented it (None: none)."""
    if mask is None:
        return ScanView(wrist_rad, None, 0.0)
    try:
        corners = perceive(frame, grasp_pixel, grasp_point).corners
    except PerceptionError:
        corners = ()
    return ScanView(wrist_rad, corners[0].group if corners else None, visible_area_m2(frame, mask))
