"""Which scan view a new hang is unfolded from."""

from __future__ import annotations

from unfold_towel.tasks.scan import ScanView


def test_the_most_corner_like_corner_wins_over_width_and_width_breaks_ties() -> None:
    views = [
        ScanView(0.0, "square_over_background", 0.08),
        ScanView(1.0, "square_over_cloth", 0.03),
        ScanView(2.0, None, 0.12),
        ScanView(3.0, "square_over_cloth", 0.05),
        ScanView(4.0, "not_square", 0.10),
    ]
    assert [v.wrist_rad for v in sorted(views, key=ScanView.rank)] == [3.0, 1.0, 0.0, 4.0, 2.0]
