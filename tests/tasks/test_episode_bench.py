"""The episode benchmark's contract: both strategies on the same seeds, judged by truth."""

from __future__ import annotations

import re
import statistics

import pytest
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import CellConfig, SimConfig, TaskConfig
from unfold_towel.geometry import JointConfiguration
from unfold_towel.perception.corners import GROUPS
from unfold_towel.robots.sim.backend import SimWorld
from unfold_towel.tasks.episode_bench import Episode, run_episode_bench, summarise
from unfold_towel.tasks.grasp_tally import (
    GraspTruth,
    cloth_in_arms,
    describe_grasps,
    summarise_grasps,
)


def test_bench_runs_both_strategies_on_the_same_seeds(
    config: CellConfig, capsys: pytest.CaptureFixture[str]
) -> None:
    small = config.model_copy(
        update={
            "sim": SimConfig(towel_size_m=(0.5, 0.4), towel_spacing_m=0.05, style="clean"),
            "task": TaskConfig(settle_s=1.0, max_regrasps=1),
        }
    )
    result = run_episode_bench(small, count=2, seed=7)
    for summary in (result, result["baseline"]):
        assert 0.0 <= summary["success_rate"] <= 1.0
        assert summary["mean_regrasps"] <= 1
        assert summary["median_episode_s"] > 0.0
        assert "error" not in summary["results"]
        # The configured style, every episode counted under it.
        assert summary["by_style"]["clean"]["episodes"] == 2
    assert [row["seed"] for row in result["per_seed"]] == [7, 8]
    for row in result["per_seed"]:
        assert row["style"] == "clean"
        assert set(row["corners_held"]) == set(config.arms)
        assert set(row["corner_distance_m"]) == set(config.arms)
    assert result["max_regrasps"] == 1
    # The grasp tally: every grasp made while a corner was held, with what it caught.
    grasps = [g for row in result["per_seed"] for g in row["grasps"]]
    tally = result["grasps"]
    assert tally["made"] == len(grasps) >= 2  # at least one grasp per episode
    assert tally["handovers"] + tally["for_a_corner"] == tally["made"]
    at_corner = tally["corner_alone"] + tally["corner_with_another_sheet"]
    assert tally["at_a_neighbouring_corner"] == at_corner == sum(g["at_corner"] for g in grasps)
    assert all(g["sheets"] >= 1 and g["holder_sheets"] >= 1 and g["checked"] for g in grasps)
    kinds = {*GROUPS, "lowest_point", "mapped"}
    assert all(g["target"] in kinds for g in grasps), grasps
    assert sum(t["made"] for t in tally["by_target"].values()) == tally["made"]
    for row in result["per_seed"]:
        # The first grasp is made from the handed corner: where it aimed and what it
        # caught are measured from that corner's neighbours, the same way the corner
        # is judged.
        first = row["grasps"][0]
        assert first["aimed_m"] is not None
        assert first["caught_m"] is not None
        assert first["at_corner"] == (first["caught_m"] <= 0.05)
        # An unfolded towel was opened by a grasp the tally saw.
        assert not row["unfolded"] or any(g["opened"] for g in row["grasps"])
    # A spread check both judged and gave its verdict; the task's own belief ends an
    # episode at once, so only an episode's last grasp can be believed.
    assert all((g["opened"] is None) == (g["believed"] is None) for g in grasps)
    assert all((g["opened"] is None) == (g["cloth_in_arms"] is None) for g in grasps)
    for row in result["per_seed"]:
        believed = [g["believed"] for g in row["grasps"]]
        assert not any(believed[:-1])
        assert bool(believed and believed[-1]) == (row["ours"] == "done")
    # Each episode's progress line gives its simulated seconds, which the summary's
    # median is taken over, apart from the wall-clock seconds it took.
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 4, lines
    simulated = [float(line.split(" s simulated")[0].rsplit(", ", 1)[1]) for line in lines]
    assert all(line.endswith(" s wall") for line in lines), lines
    # And its grasp tally, as the summary counts it.
    made = [_grasps_made(line) for line in lines]
    assert sum(made[:2]) == result["grasps"]["made"]
    assert sum(made[2:]) == result["baseline"]["grasps"]["made"]
    assert abs(statistics.median(simulated[:2]) - result["median_episode_s"]) < 0.1
    assert abs(statistics.median(simulated[2:]) - result["baseline"]["median_episode_s"]) < 0.1


def _grasps_made(line: str) -> int:
    """The count of a progress line's grasp tally: "1 grasp (...", "3 grasps (..."."""
    found = re.search(r", (\d+) grasps? \(", line)
    assert found, line
    return int(found.group(1))


def _done(distances: dict[str, float | None], unfolded: bool) -> Episode:
    return Episode(
        seed=0,
        strategy="topology",
        result="done",
        unfolded=unfolded,
        neighbours_held=unfolded,
        believed=True,
        style="clean",
        corners_held={},
        corner_distance_m=distances,
        regrasps=1,
        episode_s=30.0,
        wall_s=60.0,
        reason="",
    )


def test_a_false_done_a_few_centimetres_from_a_corner_counts_as_a_near_miss() -> None:
    summary = summarise(
        [
            _done({"left": 0.0, "right": 0.09}, unfolded=False),  # near miss
            _done({"left": 0.0, "right": 0.30}, unfolded=False),  # mid-side: no near miss
            _done({"left": 0.0, "right": 0.02}, unfolded=False),  # corners, not open
            _done({"left": 0.0, "right": 0.0}, unfolded=True),
        ]
    )
    assert summary["false_unfolded"] == 3
    assert summary["false_unfolded_near_miss"] == 1


def test_the_grasp_tally_sets_handovers_aside_and_splits_corners_by_the_sheets_caught() -> None:
    grasps = [
        GraspTruth(False, 1, 1, "lowest_point", checked="handover"),
        GraspTruth(True, 2, 1, "square_over_cloth", "spread", False, aimed_m=0.02, caught_m=0.0),
        GraspTruth(
            True, 1, 1, "square_over_background", "spread", True, True, aimed_m=0.0, caught_m=0.03
        ),
        # Aimed at the corner, caught 8 cm off it: a near miss made in the reach.
        GraspTruth(False, 1, 1, "not_square", checked="taut", aimed_m=0.04, caught_m=0.08),
        GraspTruth(
            False,
            1,
            1,
            "mapped",
            "spread",
            True,
            False,
            failed=("uneven", "step"),
            aimed_m=0.3,
            caught_m=0.28,
            cloth_in_arms=18,
        ),
        # The free gripper took its corner alone, but the holder pinched a fold with its
        # own: that towel cannot open, and the tally keeps it apart.
        GraspTruth(
            True, 1, 2, "square_over_cloth", "spread", False, False, aimed_m=0.0, cloth_in_arms=3
        ),
    ]
    tally = summarise_grasps(grasps)
    line = describe_grasps(tuple(grasps))
    assert line.startswith("6 grasps (1 handover, 3 at a corner"), line
    assert line.endswith("4 aimed at a corner, 1 near miss)"), line
    assert "1 of all opened turned down by the check (step 1, uneven 1)," in line, line
    assert " 2 checked with cloth through an arm," in line, line
    assert (tally["aimed_at_a_neighbouring_corner"], tally["aimed_there_caught_elsewhere"]) == (
        4,
        1,
    )
    assert tally["near_misses"] == 1
    assert (tally["made"], tally["handovers"], tally["for_a_corner"]) == (6, 1, 5)
    assert tally["at_a_neighbouring_corner"] == 3
    assert (tally["corner_alone"], tally["corner_with_another_sheet"]) == (2, 1)
    assert tally["holder_with_another_sheet"] == 1
    assert (tally["both_corners_alone"], tally["opened_both_corners_alone"]) == (1, 1)
    assert tally["checked_with_cloth_in_arms"] == 2
    # The mapped grasp's open towel hung through an arm; the other towel was shut.
    assert tally["opened_turned_down_with_cloth_in_arms"] == 1
    assert (tally["opened_corner_alone"], tally["opened_corner_with_another_sheet"]) == (1, 0)
    assert tally["opened_elsewhere"] == 1
    assert tally["opened_turned_down"] == 1  # the check missed the mapped grasp's spread
    assert tally["opened_turned_down_by"] == {"step": 1, "uneven": 1}
    tip = tally["by_target"]["square_over_cloth"]
    assert (
        tip["made"],
        tip["corner_with_another_sheet"],
        tip["opened_corner_with_another_sheet"],
    ) == (2, 1, 0)
    assert tally["by_target"]["lowest_point"]["handovers"] == 1


def test_cloth_hanging_through_an_arm_is_counted(
    config: CellConfig, cell: CellModel, q_hold: JointConfiguration
) -> None:
    """The simulated cloth passes through links it would drape over on a real cell: the
    tally counts the vertices inside them, at the flange where the wrist's envelope is."""
    small = config.model_copy(
        update={"sim": SimConfig(towel_size_m=(0.5, 0.4), towel_spacing_m=0.05, style="clean")}
    )
    world = SimWorld(small, cell, q_hold, seed=7)
    before = cloth_in_arms(world)
    vertices = world.cloth.vertices().copy()
    lowest = int(vertices[:, 2].argmin())  # the towel's bottom: nowhere near an arm
    assert cell.arm_distance(world.q, vertices[lowest : lowest + 1])[0] > 0.0
    for arm in small.arms:
        vertices[lowest] = cell.frame_pose(world.q, small.arms[arm].flange_link)[:3, 3]
        world.cloth.set_vertices(vertices)
        assert cloth_in_arms(world) == before + 1


def test_true_targets_run_against_the_strategy_s_own(config: CellConfig) -> None:
    small = config.model_copy(
        update={
            "sim": SimConfig(towel_size_m=(0.5, 0.4), towel_spacing_m=0.05, style="clean"),
            "task": TaskConfig(settle_s=1.0, max_regrasps=1),
        }
    )
    result = run_episode_bench(small, count=1, seed=7, targets="true")
    assert result["targets"] == "true"
    assert "baseline" not in result
    assert "error" not in result["results"]
    assert "error" not in result["own_targets"]["results"]
    (row,) = result["per_seed"]
    assert {"own_targets", "own_targets_unfolded", "own_targets_reason"} <= set(row)
    # A clean hang is held by its corner throughout: every grasp aims at a true corner,
    # at its vertex, and none hands the hold over.
    assert row["grasps"], row
    for grasp in row["grasps"]:
        assert grasp["target"] == "true_corner", row["grasps"]
        assert grasp["aimed_m"] is not None, row["grasps"]
        assert grasp["aimed_m"] < 0.03, row["grasps"]
    assert "true_corner" not in result["own_targets"]["grasps"]["by_target"]
