"""The target benchmark scores candidates where a pinch would close, on the towel."""

from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig, SimConfig, TaskConfig
from unfold_towel.errors import HardwareError
from unfold_towel.robots.sim.backend import SimWorld, sim_cell
from unfold_towel.tasks import target_bench
from unfold_towel.tasks.episode_bench import planner_for
from unfold_towel.tasks.records import Candidate, StepRecord
from unfold_towel.tasks.target_bench import StepScore, _Scorer, run_target_bench
from unfold_towel.tasks.unfold import UnfoldTask

from tests.conftest import with_one_layer_gaps

WIDTH, HEIGHT = 0.5, 0.4


def _small(config: CellConfig) -> CellConfig:
    return config.model_copy(
        update={
            "sim": SimConfig(towel_size_m=(WIDTH, HEIGHT), towel_spacing_m=0.05, style="clean"),
            "task": TaskConfig(settle_s=1.0),
        }
    )


def test_candidates_at_the_corners_score_their_distance_on_the_towel(config: CellConfig) -> None:
    small = _small(config)
    planner = planner_for(small)
    _, q = planner.holding_configuration()
    world = SimWorld(small, planner.cell, q, 0)
    task = UnfoldTask(small, planner.cell, planner, sim_cell(world))
    scorer = _Scorer(world, task, seed=0, steps=3)
    vertices = world.cloth.vertices()

    def at(ab: tuple[float, float], handover: bool = False) -> Candidate:
        k = int(np.argmin(np.linalg.norm(world.towel_ab - np.array(ab), axis=1)))
        # A centimetre off the vertex, as a candidate read off a frame would be.
        point = vertices[k] + np.array([0.0, 0.01, 0.0])
        return Candidate(point, 0.0, None, None, "test", handover=handover)

    neighbour, opposite = at((WIDTH, 0.0)), at((WIDTH, HEIGHT))
    scorer.inferred(StepRecord(1, "unfold", candidates=[neighbour, opposite]))
    scorer.inferred(
        StepRecord(2, "unfold", candidates=[at((WIDTH, HEIGHT), handover=True), opposite])
    )
    first, second = scorer.scores
    assert first.held == "held"
    assert first.handed
    assert (first.first_m, first.best_m, first.best_rank) == (0.0, 0.0, 0)
    assert first.lowest_m is None
    # The opposite corner lies a side from either neighbour: the shorter one.
    assert second.first_m == second.best_m == HEIGHT
    assert second.lowest_m == 0.0  # the lowest point is taken for the nearest free corner
    assert second.candidates == 1
    assert (first.kinds, first.distances_m) == (("mapped", "mapped"), (0.0, HEIGHT))
    # Hung by a corner, the 0.4 m side's corner first, both about a side from the TCP.
    assert len(first.from_holder_over_side) == len(first.drop_over_hang) == 2
    assert all(0.5 < r <= 1.05 for r in first.from_holder_over_side), first
    assert first.hang_over_diagonal is not None
    assert 0.5 < first.hang_over_diagonal <= 1.05
    kinds = target_bench.summarise(scorer.scores)["by_kind"]
    assert kinds["mapped"] == {
        "listed": 3,
        "listed_at_corner_rate": round(1 / 3, 3),
        "first": 2,
        "first_at_corner_rate": 0.5,
    }


def test_the_bench_scores_the_handed_corner_then_the_one_taken(config: CellConfig) -> None:
    small = _small(config)
    # A holder that takes any cloth for more than one layer, so the corner handed to it is
    # not kept as the corner held however clean it hangs; the other gripper reads as usual.
    small = with_one_layer_gaps(small, {small.hold.arm: 1e-4})
    result = run_target_bench(small, count=1, seed=7)
    assert result["errors"] == {}
    handed, taken = result["per_step"]
    # A clean hang: the first grasp takes the lowest point, the opposite corner, and the
    # holder lets go, so the second frame hangs from it.
    assert handed["held"] == "held"
    assert handed["handed"]
    assert handed["lowest_m"] is not None
    assert handed["lowest_m"] <= 0.05
    assert taken["held"] == "opposite"
    assert not taken["handed"]
    assert taken["lowest_m"] is None
    assert result["handed_corner"]["frames"] == result["own_corner"]["frames"] == 1
    assert result["handed_corner"]["lowest_far"] == 0


def test_a_seed_that_crashes_is_reported_and_the_rest_still_scored(
    config: CellConfig, monkeypatch: pytest.MonkeyPatch
) -> None:
    def score_seed(config: CellConfig, seed: int) -> list[StepScore]:
        if seed == 4:
            raise HardwareError("left wrist cannot turn the towel by 3.10 rad")
        return [StepScore(seed, 1, "clean", "held", True, True, 2, 0.0, 0.0, 0, 0.01)]

    # The pool forks, so its workers see the module as patched here.
    monkeypatch.setattr(target_bench, "score_seed", score_seed)
    result = target_bench.run_target_bench(config, count=2, seed=3)
    assert result["errors"] == {4: "HardwareError('left wrist cannot turn the towel by 3.10 rad')"}
    assert result["handed_corner"]["frames"] == 1
    assert result["handed_corner"]["first_at_corner_rate"] == 1.0


def test_taut_sides_span_the_clean_hangs_only() -> None:
    def score(hang: float, taut: tuple[float, float], drop: tuple[float, float]) -> StepScore:
        return StepScore(
            0, 1, "clean", "held", True, True, 1, 0.0, 0.0, 0, None,
            hang_over_diagonal=hang, from_holder_over_side=taut, drop_over_hang=drop,
        )  # fmt: skip

    spans = target_bench.taut_sides(
        [
            score(0.99, (0.9, 1.0), (0.5, 0.8)),
            score(0.96, (0.85, 0.95), (0.4, 0.9)),
            score(0.7, (0.3, 0.4), (0.1, 0.2)),  # folded: shortened, left out
        ]
    )
    assert spans["clean_hangs"] == 2
    assert spans["short_side"] == {
        "from_holder_over_side": [0.85, 0.9],
        "drop_over_hang": [0.4, 0.5],
    }
    assert spans["long_side"] == {
        "from_holder_over_side": [0.95, 1.0],
        "drop_over_hang": [0.8, 0.9],
    }
