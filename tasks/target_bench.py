"""``unfold-towel bench targets``: the grasp candidates of an episode's first steps, scored
by ground truth.

An episode of the episode benchmark takes minutes, and whether it ends unfolded
depends on a chain of steps; what decides most of them is whether the points
the task would grasp lie at a corner next to the held one. This bench runs the
topology strategy on the same seeded scenarios, as the episode benchmark does,
and stops it at its second inference: the frame of the corner handed to the
cell, and the frame after the first grasp (on most seeds with cloth pinched in
at the handed corner the lowest point was taken and the holder let go, so the
towel hangs from the corner the robot took itself; a handed corner its fingers
read as one layer is kept, and its second frame is after a regrasp). At each,
every candidate the task listed is scored where a pinch there would close: on
the towel, from the cloth vertex nearest the candidate to the nearer corner
next to the one held. The lowest point is scored against
the nearest corner not held, which is what it is taken for.
Each scored step also says where the neighbouring corners hung: how far from the
holder, over their side's length, and how far down, over the hang.
Nothing here steers the task: the observer reads the world after the task
has decided, and the run is cut short by raising out of it.
"""

from __future__ import annotations

import statistics
import sys
from concurrent.futures import ProcessPoolExecutor
from contextlib import suppress
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.backend import NEIGHBOUR_WITHIN_M, SimWorld, sim_cell
from unfold_towel.robots.sim.truth import CORNER_NAMES
from unfold_towel.tasks.episode_bench import planner_for
from unfold_towel.tasks.grasp_tally import target_kind
from unfold_towel.tasks.observe import TaskObserver
from unfold_towel.tasks.records import StepRecord
from unfold_towel.tasks.unfold import Strategy, UnfoldTask

STEPS = 2
"""Inferences scored per seed: the corner handed over, and the frame after the first grasp."""
FAR_M = 0.10
"""A lowest point farther than this from any free corner took something else (a flying
pixel, a fold's bottom)."""


@dataclass(frozen=True)
class StepScore:
    seed: int
    step: int
    style: str
    """How the towel hung when handed over (ground truth)."""
    held: str | None
    """The corner the holder pinches, ground truth; None when it holds none within
    NEIGHBOUR_WITHIN_M (the step's candidates are then not scored)."""
    handed: bool
    """The holder still holds the corner handed to the cell."""
    neighbour_visible: bool
    """A corner next to the one held is in view (some towel pixel of the noise-free view
    within 2 cm of it on the towel): no detector finds a corner that is not."""
    candidates: int
    """Candidates other than the lowest point, in the task's order."""
    first_m: float | None
    """The first of them: distance on the towel to the nearer neighbouring corner."""
    best_m: float | None
    best_rank: int | None
    lowest_m: float | None
    """The lowest point, when listed: distance on the towel to the nearest corner not held."""
    hang_over_diagonal: float | None = None
    """How far the lowest cloth hangs below the holder's TCP, over the towel's diagonal."""
    from_holder_over_side: tuple[float, ...] = ()
    """Each neighbouring corner's distance from the holder's TCP over the length of the
    side that joins it to the held corner, the short side's first: near 1, that side
    hangs taut."""
    drop_over_hang: tuple[float, ...] = ()
    """Each neighbouring corner's height below the holder's TCP over the hang, in the
    same order: where down the hang to look for it."""
    kinds: tuple[str, ...] = ()
    """Each candidate's kind (:func:`target_kind`), in the task's order, the lowest point
    aside: which kinds lie at a corner is what an order of them should follow."""
    distances_m: tuple[float, ...] = ()


class _ScoredError(Exception):
    """Raised out of the task once the last step to score is scored."""


class _Scorer(TaskObserver):
    def __init__(self, world: SimWorld, task: UnfoldTask, seed: int, steps: int) -> None:
        self.world, self.task, self.seed, self.steps = world, task, seed, steps
        self.handed_arm = task.holder
        self.scores: list[StepScore] = []

    def inferred(self, step: StepRecord) -> None:
        world = self.world
        holder = self.task.holder
        held = world.judge().corners_held[holder]
        distances: list[float] = []
        kinds: list[str] = []
        lowest = None
        visible = False
        hang = None
        taut: list[float] = []
        drops: list[float] = []
        if held is not None:
            seen = world.corners_seen()
            corners = np.array([corner.towel_ab for corner in seen])
            vertices = world.cloth.vertices()
            k = CORNER_NAMES.index(held)
            neighbours = [k ^ 1, k ^ 2]
            visible = any(seen[j].visible for j in neighbours)
            free = [j for j in range(4) if j != k]
            tcp = world.cell.tcp_pose(world.q, holder)[:3, 3]
            hang_m = float(np.linalg.norm(vertices[np.argmin(vertices[:, 2])] - tcp))
            hang = hang_m / float(np.linalg.norm(corners[k ^ 3] - corners[k]))
            sides = sorted(neighbours, key=lambda j: float(np.linalg.norm(corners[j] - corners[k])))
            for j in sides:
                corner = vertices[np.argmin(np.linalg.norm(world.towel_ab - corners[j], axis=1))]
                side = float(np.linalg.norm(corners[j] - corners[k]))
                taut.append(round(float(np.linalg.norm(corner - tcp)) / side, 3))
                drops.append(round(float(tcp[2] - corner[2]) / hang_m, 3))
            for candidate in step.candidates:
                # Where a pinch there would close: the cloth nearest the point.
                nearest = np.argmin(np.linalg.norm(vertices - candidate.point_in_base, axis=1))
                to_corners = np.linalg.norm(corners - world.towel_ab[nearest], axis=1)
                if candidate.handover:
                    lowest = float(to_corners[free].min())
                else:
                    distances.append(float(to_corners[neighbours].min()))
                    kinds.append(target_kind(candidate))
        best = int(np.argmin(distances)) if distances else None
        self.scores.append(
            StepScore(
                seed=self.seed,
                step=step.index,
                style=world.hanging.style.value,
                held=held,
                handed=holder == self.handed_arm and held == "held",
                neighbour_visible=visible,
                candidates=len(distances),
                first_m=round(distances[0], 3) if distances else None,
                best_m=None if best is None else round(distances[best], 3),
                best_rank=best,
                lowest_m=None if lowest is None else round(lowest, 3),
                hang_over_diagonal=None if hang is None else round(hang, 3),
                from_holder_over_side=tuple(taut),
                drop_over_hang=tuple(drops),
                kinds=tuple(kinds),
                distances_m=tuple(round(d, 3) for d in distances),
            )
        )
        if len(self.scores) >= self.steps:
            raise _ScoredError


def score_seed(config: CellConfig, seed: int, steps: int = STEPS) -> list[StepScore]:
    planner = planner_for(config)
    _, q = planner.holding_configuration()
    world = SimWorld(config, planner.cell, q, seed)
    task = UnfoldTask(config, planner.cell, planner, sim_cell(world), strategy=Strategy.TOPOLOGY)
    scorer = _Scorer(world, task, seed, steps)
    task.observers = (scorer,)
    with suppress(_ScoredError):
        task.run()
    return scorer.scores


def _score(job: tuple[CellConfig, int]) -> tuple[list[StepScore], str | None]:
    """One seed's scores; a crash is that seed's error, reported, rather than the end of a
    long run."""
    try:
        return score_seed(*job), None
    except Exception as error:  # reported per seed, with its message
        return [], repr(error)


def summarise(scores: list[StepScore]) -> dict[str, Any]:
    scored = [s for s in scores if s.first_m is not None]
    firsts = [s.first_m for s in scored if s.first_m is not None]
    bests = [s.best_m for s in scored if s.best_m is not None]
    lowest = [s.lowest_m for s in scores if s.lowest_m is not None]
    return {
        "frames": len(scores),
        "scored": len(scored),
        "no_corner_held": sum(s.held is None for s in scores),
        "neighbour_visible_rate": _rate(sum(s.neighbour_visible for s in scored), len(scored)),
        "first_at_corner_rate": _at_corner_rate(firsts),
        "any_at_corner_rate": _at_corner_rate(bests),
        "median_first_m": round(statistics.median(firsts), 3) if firsts else None,
        "lowest_points": len(lowest),
        "median_lowest_m": round(statistics.median(lowest), 3) if lowest else None,
        "lowest_far": sum(d > FAR_M for d in lowest),
        "by_kind": by_kind(scored),
        "taut_sides": taut_sides(scored),
    }


CLEAN_HANG = 0.95
"""A hang this close to the diagonal is a corner's clean hang: no fold shortens it."""


def taut_sides(scores: list[StepScore]) -> dict[str, Any]:
    """Over clean hangs, the range of each neighbouring corner's distance from the holder
    (over its side) and drop (over the hang), short side and long: how regularly a towel
    hung from a corner holds its neighbours, for a detector or a ranking to lean on."""
    clean = [
        s for s in scores if s.hang_over_diagonal is not None and s.hang_over_diagonal >= CLEAN_HANG
    ]

    def span(values: list[float]) -> list[float] | None:
        return [min(values), max(values)] if values else None

    return {
        "clean_hangs": len(clean),
        **{
            side: {
                "from_holder_over_side": span([s.from_holder_over_side[i] for s in clean]),
                "drop_over_hang": span([s.drop_over_hang[i] for s in clean]),
            }
            for i, side in enumerate(("short_side", "long_side"))
        },
    }


def by_kind(scores: list[StepScore]) -> dict[str, dict[str, Any]]:
    """Per kind of candidate: how often it is listed and how often it lies within
    NEIGHBOUR_WITHIN_M of a neighbouring corner, listed anywhere and listed first."""
    out: dict[str, dict[str, Any]] = {}
    for kind in sorted({k for s in scores for k in s.kinds}):
        listed = [
            d for s in scores for k, d in zip(s.kinds, s.distances_m, strict=True) if k == kind
        ]
        first = [s.distances_m[0] for s in scores if s.kinds and s.kinds[0] == kind]
        out[kind] = {
            "listed": len(listed),
            "listed_at_corner_rate": _at_corner_rate(listed),
            "first": len(first),
            "first_at_corner_rate": _at_corner_rate(first),
        }
    return out


def _at_corner_rate(distances: list[float]) -> float | None:
    """How many of ``distances`` lie within NEIGHBOUR_WITHIN_M of a neighbouring corner."""
    return _rate(sum(d <= NEIGHBOUR_WITHIN_M for d in distances), len(distances))


def _rate(count: int, total: int) -> float | None:
    return round(count / total, 3) if total else None


def run_target_bench(config: CellConfig, count: int, seed: int, jobs: int = 1) -> dict[str, Any]:
    scores: list[StepScore] = []
    errors: dict[int, str] = {}
    seeds = range(seed, seed + count)
    with ProcessPoolExecutor(max(jobs, 1)) as pool:
        for done, (s, (seed_scores, error)) in enumerate(
            zip(seeds, pool.map(_score, [(config, s) for s in seeds]), strict=True), 1
        ):
            scores.extend(seed_scores)
            if error is not None:
                errors[s] = error
            lines = [
                f"seed {x.seed} step {x.step}: first {x.first_m} best {x.best_m}"
                for x in seed_scores
            ]
            print(
                f"[{done}/{count}] " + ("; ".join(lines) or f"seed {s}: {error}"),
                file=sys.stderr,
                flush=True,
            )
    handed = [s for s in scores if s.handed]
    taken = [s for s in scores if not s.handed]
    return {
        "seeds": count,
        "seed": seed,
        "within_m": NEIGHBOUR_WITHIN_M,
        "errors": errors,
        "handed_corner": summarise(handed),
        "own_corner": summarise(taken),
        "handed_corner_by_style": {
            style: summarise([s for s in handed if s.style == style])
            for style in sorted({s.style for s in handed})
        },
        "per_step": [asdict(s) for s in scores],
    }
