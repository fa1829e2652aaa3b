"""The episode benchmark's contract: both strategies on the same seeds, judged by truth."""

from __future__ import annotations

from unfold_towel.configs.cell import CellConfig, SimConfig, TaskConfig
from unfold_towel.tasks.episode_bench import run_episode_bench


def test_bench_runs_both_strategies_on_the_same_seeds(config: CellConfig) -> None:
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
    assert result["max_regrasps"] == 1
