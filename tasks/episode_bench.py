"""``unfold-towel bench episodes``: whole simulated unfoldings, judged by ground truth.

Each seed is one scenario (towel size, how it hangs, sensor noise); the same
scenarios run twice in one command, once with the topology strategy and once
with the baseline (lowest-point regrasping, no topology), so the two columns
compare like with like. With ``--targets true`` the topology strategy is given the
true neighbouring corners as its targets (``true_targets``, an oracle) and is
compared with its own targets on the same scenarios instead: what it still loses
is lost after the target. Success is what the simulation says at the end (two
neighbouring corners held, spread, the towel hanging open below them), never
what the robot believes; how often the robot's belief was wrong is reported
beside it, and how often the right corners were held with the towel not open.
"""

from __future__ import annotations

import statistics
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from typing import Any

from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.backend import NEIGHBOUR_WITHIN_M, SimWorld, sim_cell
from unfold_towel.tasks.grasp_tally import (
    NEAR_MISS_M,
    GraspTally,
    GraspTruth,
    describe_grasps,
    plural,
    summarise_grasps,
)
from unfold_towel.tasks.states import State
from unfold_towel.tasks.true_targets import TrueCorners
from unfold_towel.tasks.unfold import Strategy, UnfoldTask


@dataclass(frozen=True)
class Episode:
    seed: int
    strategy: str
    result: str
    unfolded: bool
    """Ground truth at the end: two neighbouring corners held, spread, hanging open."""
    neighbours_held: bool
    """Ground truth at the end: two neighbouring corners held and spread, open or not."""
    believed: bool
    """The robot ended in DONE."""
    style: str
    """How the scenario's towel hung at the start (ground truth, for reading the figures)."""
    corners_held: dict[str, str | None]
    """Ground truth at the end: per arm, the corner its gripper pinches within 5 cm."""
    corner_distance_m: dict[str, float | None]
    """Ground truth at the end: per arm, how near a corner the cloth it pinches comes."""
    regrasps: int
    episode_s: float
    """Simulated cell time from the first capture to the end."""
    wall_s: float
    reason: str
    grasps: tuple[GraspTruth, ...] = ()
    """Ground truth of each grasp made while a corner was held (``grasp_tally``)."""


_PLANNERS: dict[str, GraspPlanner] = {}


def planner_for(config: CellConfig) -> GraspPlanner:
    """One planner per cell and worker process: building the model and its collision
    pairs costs more than a short simulated run."""
    key = config.model_dump_json()
    if key not in _PLANNERS:
        _PLANNERS[key] = GraspPlanner(CellModel.from_config(config))
    return _PLANNERS[key]


TRUE_TARGETS = "topology, true targets"
"""The strategy label of an episode given the true corners (``true_targets``)."""


def run_episode(
    config: CellConfig, seed: int, strategy: Strategy, true_targets: bool = False
) -> Episode:
    planner = planner_for(config)
    model = planner.cell
    started = time.perf_counter()
    _, q = planner.holding_configuration()
    world = SimWorld(config, model, q, seed)
    tally = GraspTally(world)
    task = UnfoldTask(
        config,
        model,
        planner,
        sim_cell(world),
        strategy=strategy,
        observers=[tally],
        targets=TrueCorners(world) if true_targets else None,
    )
    tally.task = task
    outcome = task.run()
    judgement = world.judge()
    return Episode(
        seed=seed,
        strategy=TRUE_TARGETS if true_targets else strategy.value,
        result=outcome.state.value,
        unfolded=judgement.unfolded,
        neighbours_held=judgement.neighbours_held,
        believed=outcome.state is State.DONE,
        style=world.hanging.style.value,
        corners_held=judgement.corners_held,
        corner_distance_m=judgement.corner_distance_m,
        regrasps=outcome.regrasps,
        episode_s=outcome.duration_s,
        wall_s=time.perf_counter() - started,
        reason=outcome.reason,
        grasps=tuple(tally.grasps),
    )


_Job = tuple[CellConfig, int, Strategy, bool]


def _run(job: _Job) -> Episode:
    """One episode; a crash is recorded as that episode's result (and counts as a failure)
    rather than losing the rest of a long run."""
    try:
        return run_episode(*job)
    except Exception as error:  # reported per episode, with its message
        _, seed, strategy, true_targets = job
        return Episode(
            seed=seed,
            strategy=TRUE_TARGETS if true_targets else strategy.value,
            result="error",
            unfolded=False,
            neighbours_held=False,
            believed=False,
            style="",
            corners_held={},
            corner_distance_m={},
            regrasps=0,
            episode_s=0.0,
            wall_s=0.0,
            reason=repr(error),
        )


def summarise(episodes: list[Episode]) -> dict[str, Any]:
    return {
        "success_rate": round(sum(e.unfolded for e in episodes) / len(episodes), 4),
        "neighbours_held_rate": round(sum(e.neighbours_held for e in episodes) / len(episodes), 4),
        "mean_regrasps": round(statistics.fmean(e.regrasps for e in episodes), 3),
        "median_episode_s": round(statistics.median(e.episode_s for e in episodes), 2),
        "believed_unfolded_rate": round(sum(e.believed for e in episodes) / len(episodes), 4),
        "false_unfolded": sum(e.believed and not e.unfolded for e in episodes),
        "false_unfolded_near_miss": sum(
            e.believed and not e.unfolded and _near_miss(e) for e in episodes
        ),
        "results": dict(Counter(e.result for e in episodes)),
        "median_wall_s": round(statistics.median(e.wall_s for e in episodes), 1),
        "by_style": {
            style: {
                "episodes": sum(e.style == style for e in episodes),
                "unfolded": sum(e.unfolded for e in episodes if e.style == style),
                "false_unfolded": sum(
                    e.believed and not e.unfolded for e in episodes if e.style == style
                ),
            }
            for style in sorted({e.style for e in episodes})
        },
        "grasps": summarise_grasps([g for e in episodes for g in e.grasps]),
    }


def _near_miss(episode: Episode) -> bool:
    distances = list(episode.corner_distance_m.values())
    return (
        len(distances) == 2
        and all(d is not None and d <= NEAR_MISS_M for d in distances)
        and any(d is not None and d > NEIGHBOUR_WITHIN_M for d in distances)
    )


def run_episode_bench(
    config: CellConfig, count: int, seed: int, jobs: int = 1, targets: str = "own"
) -> dict[str, Any]:
    """``targets`` "own" compares the topology strategy with the baseline; "true" gives it
    the true corners and compares that with its own targets (under ``own_targets``)."""
    seeds = range(seed, seed + count)
    if targets == "true":
        work = [(config, s, Strategy.TOPOLOGY, given) for given in (True, False) for s in seeds]
        first, other, key = TRUE_TARGETS, Strategy.TOPOLOGY.value, "own_targets"
    else:
        work = [(config, s, strategy, False) for strategy in Strategy for s in seeds]
        first, other, key = Strategy.TOPOLOGY.value, Strategy.LOWEST_POINT.value, "baseline"
    episodes: list[Episode] = []
    with ProcessPoolExecutor(jobs) as pool:
        for episode in pool.map(_run, work):
            episodes.append(episode)
            print(
                f"[{len(episodes)}/{len(work)}] seed {episode.seed} {episode.strategy}: "
                f"{episode.result}, {'unfolded' if episode.unfolded else 'not unfolded'}, "
                f"{plural(episode.regrasps, 'regrasp')}, {describe_grasps(episode.grasps)}, "
                f"{episode.episode_s:.1f} s simulated, "
                f"{episode.wall_s:.0f} s wall",
                file=sys.stderr,
                flush=True,
            )
    ours = [e for e in episodes if e.strategy == first]
    baseline = [e for e in episodes if e.strategy == other]
    return {
        "episodes": count,
        "seed": seed,
        "max_regrasps": config.task.max_regrasps,
        "targets": targets,
        **summarise(ours),
        key: summarise(baseline),
        "per_seed": [
            {
                "seed": a.seed,
                "style": a.style,
                "ours": a.result,
                "unfolded": a.unfolded,
                "regrasps": a.regrasps,
                "reason": a.reason,
                "corners_held": a.corners_held,
                "corner_distance_m": {
                    arm: None if d is None else round(d, 3)
                    for arm, d in a.corner_distance_m.items()
                },
                "grasps": [asdict(g) for g in a.grasps],
                key: b.result,
                f"{key}_unfolded": b.unfolded,
                f"{key}_reason": b.reason,
            }
            for a, b in zip(ours, baseline, strict=True)
        ],
    }
