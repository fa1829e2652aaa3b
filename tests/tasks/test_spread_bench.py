"""The robot's spread check against simulation ground truth, on towels held at chosen points."""

from __future__ import annotations

import pytest
from unfold_towel.configs.cell import CellConfig, SimConfig
from unfold_towel.tasks.spread_bench import CASES, run_case, run_spread_bench


@pytest.mark.parametrize(
    ("seed", "case", "neighbours_held", "unfolded"),
    [
        # A towel taken by its neighbouring corner hangs open: DONE is right.
        (2, "neighbour", True, True),
        # The right corners, but the towel hangs bunched and slanted below them.
        (3, "neighbour", True, False),
        # The opposite corner, what lowest-point regrasping takes.
        (0, "opposite", False, False),
        # A point inside the towel: the old check (top straight, nothing beyond the
        # grippers) called this one spread.
        (1, "inside", False, False),
    ],
)
def test_the_check_agrees_with_ground_truth(
    config: CellConfig, seed: int, case: str, neighbours_held: bool, unfolded: bool
) -> None:
    result = run_case(config, seed, case)
    assert result.outcome == "checked", result.reason
    assert result.neighbours_held is neighbours_held
    assert result.unfolded is unfolded
    assert result.believed is unfolded, result.reason


def test_the_bench_counts_every_case_once(config: CellConfig) -> None:
    small = config.model_copy(
        update={"sim": SimConfig(towel_size_m=(0.5, 0.4), towel_spacing_m=0.05, style="clean")}
    )
    result = run_spread_bench(small, count=1, seed=3)
    assert len(result["cases"]) == len(CASES)
    per_case = result["per_case"]
    assert set(per_case) == set(CASES)
    checked = sum(entry["checked"] for entry in per_case.values())
    not_checked = sum(sum(entry["not_checked"].values()) for entry in per_case.values())
    assert checked == result["checked"]
    assert checked + not_checked == len(CASES)
    confusion = ("true_spread", "false_spread", "missed_spread", "true_not_spread")
    assert sum(result[key] for key in confusion) == checked
    baseline = result["baseline_taut_top"]
    assert sum(baseline[key] for key in confusion) == checked
