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
from unfold_towel.robots.sim.physics_source import hanging_world, observe
from unfold_towel.robots.sim.towel import TowelSpec

SPACINGS_M = (0.05, 0.04, 0.03, 0.025)
SEEDS_PER_SPACING = 3
OPPOSITE_WITHIN_M = 0.03
RENDER_REPEATS = 20


@dataclass(frozen=True)
class SimBench:
    median_settle_s: float
    settle_s_by_vertices: dict[int, float]
    layered_fps: float
    physics_render_fps: float
    """Baseline for layered_fps: the general mesh path (rasterise a settled physics
    towel and grippers, apply the same sensor model), same camera, same run."""
    lowest_is_opposite_rate: float
    physics_configurations: int
    clean_hangs: int
    layered_frames: int


def run_sim_bench(cell: CellConfig, count: int, seed: int) -> SimBench:
    rng = np.random.default_rng(seed)
    spacing_runs = SEEDS_PER_SPACING * len(SPACINGS_M)
    seeds = [int(s) for s in rng.integers(0, 2**31, size=2 * count + spacing_runs)]

    settle = []
    for s in seeds[:count]:
        _, hanging = hanging_world(cell, np.random.default_rng(s))
        settle.append(hanging.wall_s)

    # The acceptance towel, 0.5 x 0.8 m, at each spacing: median of a few random hangs.
    by_vertices: dict[int, float] = {}
    for k, spacing in enumerate(SPACINGS_M):
        times = []
        for s in seeds[count + k * SEEDS_PER_SPACING : count + (k + 1) * SEEDS_PER_SPACING]:
            towel = TowelSpec(0.5, 0.8, spacing_m=spacing)
            world, hanging = hanging_world(cell, np.random.default_rng(s), towel)
            times.append(hanging.wall_s)
        by_vertices[world.vertex_count] = round(statistics.median(times), 3)

    render_rng = np.random.default_rng(seed)
    start = time.perf_counter()
    for _ in range(RENDER_REPEATS):
        observe(world, cell, hanging.held, render_rng)
    render_fps = RENDER_REPEATS / (time.perf_counter() - start)

    opposite = 0
    clean_seeds = seeds[count + spacing_runs :]
    for s in clean_seeds:
        world, hanging = hanging_world(cell, np.random.default_rng(s), style=HangStyle.CLEAN)
        towel = world.towel
        ab = towel.towel_coordinates(world.grid_uv, hanging.held)
        lowest = ab[int(np.argmin(world.vertices()[:, 2]))]
        far = np.array([towel.width_m, towel.height_m])
        opposite += int(np.linalg.norm(lowest - far) <= OPPOSITE_WITHIN_M)

    frames = 10 * count
    layered_frame(cell, seed)  # the first call renders the static view
    start = time.perf_counter()
    for k in range(frames):
        layered_frame(cell, seed * 100_000 + k)
    fps = frames / (time.perf_counter() - start)
    return SimBench(
        median_settle_s=round(statistics.median(settle), 3),
        settle_s_by_vertices=by_vertices,
        layered_fps=round(fps, 1),
        physics_render_fps=round(render_fps, 1),
        lowest_is_opposite_rate=round(opposite / len(clean_seeds), 3),
        physics_configurations=count,
        clean_hangs=len(clean_seeds),
        layered_frames=frames,
    )


def as_dict(result: SimBench) -> dict[str, object]:
    data = asdict(result)
    data["settle_s_by_vertices"] = {str(k): v for k, v in result.settle_s_by_vertices.items()}
    return data
