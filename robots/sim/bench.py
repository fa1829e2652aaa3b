"""``unfold-towel bench sim``: what the simulated world costs and how it behaves.

Reads ground truth freely: it judges the simulator, it is not the pipeline.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import asdict, dataclass

import numpy as np
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim.hanging import HangStyle
from unfold_towel.robots.sim.layered import layered_frame
from unfold_towel.robots.sim.physics_source import hanging_world
from unfold_towel.robots.sim.towel import TowelSpec

SPACINGS_M = (0.05, 0.04, 0.03, 0.025)
OPPOSITE_WITHIN_M = 0.03


@dataclass(frozen=True)
class SimBench:
    median_settle_s: float
    settle_s_by_vertices: dict[int, float]
    layered_fps: float
    lowest_is_opposite_rate: float
    physics_configurations: int
    clean_hangs: int
    layered_frames: int


def run_sim_bench(cell: CellConfig, count: int, seed: int) -> SimBench:
    rng = np.random.default_rng(seed)
    seeds = rng.integers(0, 2**31, size=3 * count + len(SPACINGS_M))

    settle = []
    for s in seeds[:count]:
        _, hanging = hanging_world(cell, np.random.default_rng(int(s)))
        settle.append(hanging.wall_s)

    by_vertices: dict[int, float] = {}
    for s, spacing in zip(seeds[count : count + len(SPACINGS_M)], SPACINGS_M, strict=True):
        towel = TowelSpec(0.5, 0.8, spacing_m=spacing)
        world, hanging = hanging_world(
            cell, np.random.default_rng(int(s)), towel, HangStyle.PINCHED_FOLD
        )
        by_vertices[world.vertex_count] = round(hanging.wall_s, 3)

    opposite = 0
    clean_seeds = seeds[count + len(SPACINGS_M) : 2 * count + len(SPACINGS_M)]
    for s in clean_seeds:
        world, hanging = hanging_world(cell, np.random.default_rng(int(s)), style=HangStyle.CLEAN)
        towel = world.towel
        ab = towel.towel_coordinates(world.grid_uv, hanging.held)
        lowest = ab[int(np.argmin(world.vertices()[:, 2]))]
        far = np.array([towel.width_m, towel.height_m])
        opposite += int(np.linalg.norm(lowest - far) <= OPPOSITE_WITHIN_M)

    frames = 10 * count
    layered_frame(cell, int(seeds[-1]))  # first call renders the static background
    start = time.perf_counter()
    for k in range(frames):
        layered_frame(cell, int(seed) * 100_000 + k)
    fps = frames / (time.perf_counter() - start)
    return SimBench(
        median_settle_s=round(statistics.median(settle), 3),
        settle_s_by_vertices=by_vertices,
        layered_fps=round(fps, 1),
        lowest_is_opposite_rate=round(opposite / len(clean_seeds), 3),
        physics_configurations=count,
        clean_hangs=len(clean_seeds),
        layered_frames=frames,
    )


def as_dict(result: SimBench) -> dict[str, object]:
    data = asdict(result)
    data["settle_s_by_vertices"] = {str(k): v for k, v in result.settle_s_by_vertices.items()}
    return data
