"""Which scan view a new hang is unfolded from."""

from __future__ import annotations

from unfold_towel.configs.cell import CellConfig
from unfold_towel.perception.corners import CornerCandidate
from unfold_towel.perception.motion import towel_mask
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.tasks.hold import grasp_from_cell
from unfold_towel.tasks.infer import perceive
from unfold_towel.tasks.scan import ScanView, scan_view


def test_the_most_corner_like_corner_wins_over_width_and_width_breaks_ties() -> None:
    views = [
        ScanView(0.0, "square_over_background", 0.08),
        ScanView(1.0, "square_over_cloth", 0.03),
        ScanView(2.0, None, 0.12),
        ScanView(3.0, "square_over_cloth", 0.05),
        ScanView(4.0, "not_square", 0.10),
    ]
    assert [v.wrist_rad for v in sorted(views, key=ScanView.rank)] == [3.0, 1.0, 0.0, 4.0, 2.0]


def test_a_view_is_scored_by_its_likeliest_corner_not_yet_tried(config: CellConfig) -> None:
    """Layered seed 7: perception's corners in view fall in two groups. Once the likeliest
    was grasped and let go, the view stands for the next one not tried; with every
    corner tried, for none."""
    frame = layered_frame(config, 7).frame
    pixel, point = grasp_from_cell(config, frame.camera_in_base)
    grasp = (float(pixel[0]), float(pixel[1]))
    mask = towel_mask(frame, grasp, point)
    corners = perceive(frame, grasp, point).corners
    first = corners[0]
    untried = next(c for c in corners if c.group != first.group)

    def tried(corner: CornerCandidate) -> bool:
        return corners.index(corner) < corners.index(untried)

    assert scan_view(frame, 0.5, grasp, point, mask, lambda c: False).corner_group == first.group
    view = scan_view(frame, 0.5, grasp, point, mask, tried)
    assert view.corner_group == untried.group
    assert view.wrist_rad == 0.5
    assert view.area_m2 > 0.0
    assert scan_view(frame, 0.5, grasp, point, mask, lambda c: True).corner_group is None
