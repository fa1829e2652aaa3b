"""``unfold-towel``: the command line.

It only parses, wires rooms together and turns the project's errors into
one-line messages with the exit codes a cell operator can script against:
0 success (unfolded), 1 not unfolded (or a command failed), 2 bad config or
usage, 3 hardware fault.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np
from unfold_towel.errors import ConfigError, HardwareError, UnfoldTowelError
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_FAILED = 1
EXIT_HARDWARE = 3


def default_config() -> Path:
    """The packaged default cell, so commands work from any folder."""
    return Path(str(resources.files("unfold_towel.configs").joinpath("robot.yaml")))


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="unfold-towel",
        description="Unfold a towel hanging from one gripper of a dual-arm cell.",
    )
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help="cell YAML (default: the packaged configs/robot.yaml)",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="load and validate the cell, print a summary, move nothing",
    )
    parser.add_argument(
        "--connect",
        action="store_true",
        help="with --check: connect to each real device, print its state, move nothing",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the simulated scenario")
    parser.add_argument(
        "--max-regrasps",
        type=int,
        default=None,
        help="regrasps allowed once a corner is held (default: the config's task.max_regrasps)",
    )
    parser.add_argument(
        "--report", type=Path, default=None, help="folder to write the run's report into (new)"
    )
    parser.add_argument(
        "--preview", action="store_true", help="serve a live meshcat preview of the run"
    )
    parser.add_argument(
        "--preview-html",
        type=Path,
        default=None,
        metavar="FILE",
        help="write the preview, animation included, as one self-contained HTML file",
    )
    parser.add_argument(
        "--dry-run",
        action="store_true",
        help="open no device: infer and plan one step on the simulated cell (or --frame), "
        "move nothing",
    )
    parser.add_argument(
        "--frame", type=Path, default=None, help="dry run: a recorded 16-bit depth PNG (mm)"
    )
    parser.add_argument(
        "--camera",
        type=Path,
        default=None,
        help="dry run: the frame's camera YAML (default: camera.yaml beside it)",
    )
    commands = parser.add_subparsers(dest="command")
    bench = commands.add_parser("bench", help="run a benchmark and print its numbers")
    bench.add_argument(
        "suite", choices=["arms", "sim", "perception", "topology", "episodes", "spread", "targets"]
    )
    bench.add_argument(
        "--count",
        type=int,
        default=None,
        help=(
            "cases (arms: 200, sim: 20, perception: 500, topology: 500, episodes: 50, "
            "targets: 50; spread: 20 towels, five grasps each)"
        ),
    )
    bench.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="episodes, spread, targets: processes to run them in (default 1)",
    )
    bench.add_argument(
        "--source",
        default="layered",
        help="perception and topology frames: layered (default) or physics",
    )
    bench.add_argument(
        "--targets",
        choices=["own", "true"],
        default="own",
        help=(
            "episodes: own (default) against the baseline, or true: the true neighbouring "
            "corners as targets (an oracle, ground truth) against the task's own"
        ),
    )
    bench.add_argument("--seed", type=int, default=0)
    bench.add_argument("--json", action="store_true", help="print one JSON object on the last line")
    bench.add_argument("--config", type=Path, default=None, dest="bench_config")
    simulate = commands.add_parser("simulate", help="write simulated frames with ground truth")
    simulate.add_argument("--source", required=True, help="physics or layered")
    simulate.add_argument("--seed", type=int, default=0)
    simulate.add_argument("--count", type=int, default=1)
    simulate.add_argument("--out", type=Path, required=True)
    simulate.add_argument("--config", type=Path, default=None, dest="bench_config")
    for name, help_text, out, picture in (
        (
            "features",
            "find the towel's edges and junctions in a recorded depth frame",
            "FEATURES.json",
            "the features",
        ),
        (
            "infer",
            "perception and topology on a recorded frame: layers, labels, grasp target",
            "RESULT.json",
            "the analysis",
        ),
    ):
        recorded = commands.add_parser(name, help=help_text)
        recorded.add_argument("--depth", type=Path, required=True, help="16-bit depth PNG, mm")
        recorded.add_argument("--camera", type=Path, required=True, help="the frame's camera YAML")
        recorded.add_argument("--out", type=Path, required=True, help=f"{out} to write")
        recorded.add_argument("--debug-png", type=Path, default=None, help=f"picture of {picture}")
        recorded.add_argument(
            "--grasp-pixel",
            default=None,
            help="U,V where gripper A holds the towel (default: the cell's hold pose projected)",
        )
        recorded.add_argument("--config", type=Path, default=None, dest="bench_config")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    config_path = getattr(args, "bench_config", None) or args.config or default_config()
    try:
        if args.command == "bench":
            return _bench(
                config_path,
                args.suite,
                args.count,
                args.seed,
                args.json,
                args.source,
                args.jobs,
                args.targets,
            )
        if args.command == "features":
            return _features(config_path, args)
        if args.command == "infer":
            return _infer(config_path, args)
        if args.command == "simulate":
            return _simulate(config_path, args.source, args.seed, args.count, args.out)
        if args.connect and not args.check:
            raise ConfigError("--connect", "only goes with --check")
        if args.check:
            return _check(config_path, args.connect)
        from unfold_towel.tasks.job import JobOptions, run_job

        options = JobOptions(
            seed=args.seed,
            max_regrasps=args.max_regrasps,
            report=args.report,
            preview=args.preview,
            preview_html=args.preview_html,
            dry_run=args.dry_run,
            frame=args.frame,
            camera=args.camera,
        )
        return run_job(config_path, options).exit_code
    except ConfigError as error:
        print(f"unfold-towel: config error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except HardwareError as error:
        print(f"unfold-towel: hardware fault: {error}", file=sys.stderr)
        return EXIT_HARDWARE
    except UnfoldTowelError as error:
        print(f"unfold-towel: {error}", file=sys.stderr)
        return EXIT_FAILED


def _check(config_path: Path, connect: bool) -> int:
    from unfold_towel.arms.cell_summary import describe_cell
    from unfold_towel.arms.model import CellModel
    from unfold_towel.configs.cell import load_cell
    from unfold_towel.robots.vendor import extras_needed, missing_extras

    config = load_cell(config_path)
    cell = CellModel.from_config(config)
    print(describe_cell(cell))
    needed, missing = extras_needed(config), missing_extras(config)
    if needed:
        print(
            f"drivers: {', '.join(needed)}; "
            + (
                f"missing here: {', '.join(missing)} (pip install "
                f"'unfold-towel[{','.join(missing)}]')"
                if missing
                else "all installed"
            )
        )
    if not connect:
        return EXIT_OK
    from unfold_towel.robots.real import bring_up, table

    rows = bring_up(config)
    print(table(rows))
    return EXIT_OK if all(row.ok for row in rows) else EXIT_HARDWARE


def _bench(
    config_path: Path,
    suite: str,
    count: int | None,
    seed: int,
    as_json: bool,
    source: str,
    jobs: int,
    targets: str = "own",
) -> int:
    from unfold_towel.configs.cell import load_cell

    count = (
        {
            "arms": 200,
            "sim": 20,
            "perception": 500,
            "topology": 500,
            "episodes": 50,
            "spread": 20,
            "targets": 50,
        }[suite]
        if count is None
        else count
    )
    problem = _frames_usage(source if suite in ("perception", "topology") else None, count)
    if problem is None and targets != "own" and suite != "episodes":
        problem = "--targets applies to bench episodes only"
    if problem:
        print(f"unfold-towel: {problem}", file=sys.stderr)
        return EXIT_USAGE
    config = load_cell(config_path)
    result: dict[str, object]
    if suite == "arms":
        from unfold_towel.arms.bench import run_arms_bench
        from unfold_towel.arms.model import CellModel

        result = run_arms_bench(CellModel.from_config(config), count, seed).as_dict()
    elif suite == "sim":
        from unfold_towel.robots.sim.bench import as_dict, run_sim_bench

        result = as_dict(run_sim_bench(config, count, seed))
    elif suite == "perception":
        from unfold_towel.tasks.perception_bench import run_perception_bench

        result = run_perception_bench(config, source, count, seed).as_dict()
    elif suite == "episodes":
        from unfold_towel.tasks.episode_bench import run_episode_bench

        result = run_episode_bench(config, count, seed, max(jobs, 1), targets)
    elif suite == "spread":
        from unfold_towel.tasks.spread_bench import run_spread_bench

        result = run_spread_bench(config, count, seed, jobs)
    elif suite == "targets":
        from unfold_towel.tasks.target_bench import run_target_bench

        result = run_target_bench(config, count, seed, jobs)
    else:
        from unfold_towel.tasks.topology_bench import run_topology_bench

        result = run_topology_bench(config, source, count, seed).as_dict()
    if not as_json:
        for key, value in result.items():
            print(f"{key:>24}: {value}")
    print(json.dumps(result))
    return EXIT_OK


def _frames_usage(source: str | None, count: int) -> str | None:
    """What is wrong with a frame source and count given on the command line, if anything."""
    from unfold_towel.robots.sim.sources import SOURCES

    if source is not None and source not in SOURCES:
        return f"unknown --source '{source}'; expected one of {', '.join(SOURCES)}"
    if count <= 0:
        return "--count must be positive"
    return None


def _features(config_path: Path, args: argparse.Namespace) -> int:
    from unfold_towel.perception.debug_image import draw_features
    from unfold_towel.perception.detect import detect_features
    from unfold_towel.robots.sim.dataset import read_depth_frame
    from unfold_towel.tasks.outputs import json_bytes, png_bytes, write_all

    frame = read_depth_frame(args.depth, args.camera)
    grasp, point = _grasp(config_path, args.grasp_pixel, frame)
    features = detect_features(frame, grasp, point)
    files = {args.out: json_bytes(features.to_dict())}
    if args.debug_png:
        files[args.debug_png] = png_bytes(draw_features(frame.depth_m, features))
    write_all(files)  # both or neither
    print(
        f"{args.out}: {len(features.edges)} edges, {len(features.junctions)} junctions, "
        f"{features.towel_pixels} towel pixels"
    )
    return EXIT_OK


def _infer(config_path: Path, args: argparse.Namespace) -> int:
    from unfold_towel.robots.sim.dataset import read_depth_frame
    from unfold_towel.tasks.infer import infer
    from unfold_towel.tasks.outputs import json_bytes, png_bytes, write_all
    from unfold_towel.topology.debug_image import draw_topology

    frame = read_depth_frame(args.depth, args.camera)
    grasp, point = _grasp(config_path, args.grasp_pixel, frame)
    inference = infer(frame, grasp, point)
    result = inference.result
    files = {args.out: json_bytes(result.to_dict())}
    if args.debug_png:
        picture = draw_topology(frame.depth_m, result, inference.towel_xy_m)
        files[args.debug_png] = png_bytes(picture)
    write_all(files)  # all or nothing
    analysis = result.analysis
    width, height = analysis.best.size_m
    target = (
        "no grasp target"
        if result.grasp is None
        else f"grasp at ({result.grasp.pixel[0]:.0f}, {result.grasp.pixel[1]:.0f}), "
        f"{result.grasp.distance_to_corner_m * 100:.0f} cm from the {result.grasp.corner} corner"
    )
    print(
        f"{args.out}: {len(analysis.layers)} layers, {len(analysis.configurations)} "
        f"configurations{' (tie)' if analysis.tied else ''}, towel {width:.2f} x {height:.2f} m, "
        f"{target}{', regrasp proposed' if result.regrasp else ''}"
    )
    return EXIT_OK


def _grasp(
    config_path: Path, grasp_pixel: str | None, frame: DepthFrame
) -> tuple[tuple[float, float], FloatArray | None]:
    """The grasp pixel given, or the cell's hold pose through the frame's camera pose (its
    3D point then known too)."""
    from unfold_towel.configs.cell import load_cell
    from unfold_towel.robots.sim.dataset import LEVEL_CAMERA_IN_BASE
    from unfold_towel.tasks.hold import grasp_from_cell

    if grasp_pixel is not None:
        return _pixel_argument(grasp_pixel), None
    if np.array_equal(frame.camera_in_base, LEVEL_CAMERA_IN_BASE):
        raise ConfigError(
            "--grasp-pixel", "the camera file gives no camera_in_base: pass U,V of the grasp"
        )
    pixel, point = grasp_from_cell(load_cell(config_path), frame.camera_in_base)
    return (float(pixel[0]), float(pixel[1])), point


def _pixel_argument(text: str) -> tuple[float, float]:
    try:
        u, v = (float(x) for x in text.split(","))
    except ValueError:
        raise ConfigError("--grasp-pixel", f"expected U,V in pixels, got '{text}'") from None
    return (u, v)


def _simulate(config_path: Path, source: str, seed: int, count: int, out: Path) -> int:
    from unfold_towel.configs.cell import load_cell
    from unfold_towel.robots.sim.dataset import prepare_output, write_frame
    from unfold_towel.robots.sim.sources import simulated_frame

    problem = _frames_usage(source, count)
    if problem:
        print(f"unfold-towel: {problem}", file=sys.stderr)
        return EXIT_USAGE
    config = load_cell(config_path)
    prepare_output(out)
    for k in range(count):
        simulated = simulated_frame(config, source, seed + k)
        folder = write_frame(out, k, simulated.frame, simulated.truth)
        print(f"{folder}: {source} seed {seed + k}")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
