"""``unfold-towel``: the command line.

It only parses, wires rooms together and turns the project's errors into
one-line messages with the exit codes a cell operator can script against:
0 success, 2 bad config or usage, 3 hardware fault.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

from unfold_towel.errors import ConfigError, UnfoldTowelError

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_FAILED = 1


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
    commands = parser.add_subparsers(dest="command")
    bench = commands.add_parser("bench", help="run a benchmark and print its numbers")
    bench.add_argument("suite", choices=["arms", "sim"])
    bench.add_argument("--count", type=int, default=None, help="cases (arms: 200, sim: 20)")
    bench.add_argument("--seed", type=int, default=0)
    bench.add_argument("--json", action="store_true", help="print one JSON object on the last line")
    bench.add_argument("--config", type=Path, default=None, dest="bench_config")
    simulate = commands.add_parser("simulate", help="write simulated frames with ground truth")
    simulate.add_argument("--source", required=True, help="physics or layered")
    simulate.add_argument("--seed", type=int, default=0)
    simulate.add_argument("--count", type=int, default=1)
    simulate.add_argument("--out", type=Path, required=True)
    simulate.add_argument("--config", type=Path, default=None, dest="bench_config")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    config_path = getattr(args, "bench_config", None) or args.config or default_config()
    try:
        if args.command == "bench":
            return _bench(config_path, args.suite, args.count, args.seed, args.json)
        if args.command == "simulate":
            return _simulate(config_path, args.source, args.seed, args.count, args.out)
        if args.check:
            return _check(config_path)
        print(
            "unfold-towel: the unfolding job is not available yet; run with --check to "
            "validate the cell",
            file=sys.stderr,
        )
        return EXIT_USAGE
    except ConfigError as error:
        print(f"unfold-towel: config error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except UnfoldTowelError as error:
        print(f"unfold-towel: {error}", file=sys.stderr)
        return EXIT_FAILED


def _check(config_path: Path) -> int:
    from unfold_towel.arms.cell_summary import describe_cell
    from unfold_towel.arms.model import CellModel
    from unfold_towel.configs.cell import load_cell

    config = load_cell(config_path)
    cell = CellModel.from_config(config)
    print(describe_cell(cell))
    return EXIT_OK


def _bench(config_path: Path, suite: str, count: int | None, seed: int, as_json: bool) -> int:
    from unfold_towel.configs.cell import load_cell

    count = {"arms": 200, "sim": 20}[suite] if count is None else count
    if count <= 0:
        print("unfold-towel: --count must be positive", file=sys.stderr)
        return EXIT_USAGE
    config = load_cell(config_path)
    result: dict[str, object]
    if suite == "arms":
        from unfold_towel.arms.bench import run_arms_bench
        from unfold_towel.arms.model import CellModel

        result = run_arms_bench(CellModel.from_config(config), count, seed).as_dict()
    else:
        from unfold_towel.robots.sim.bench import as_dict, run_sim_bench

        result = as_dict(run_sim_bench(config, count, seed))
    if not as_json:
        for key, value in result.items():
            print(f"{key:>24}: {value}")
    print(json.dumps(result))
    return EXIT_OK


def _simulate(config_path: Path, source: str, seed: int, count: int, out: Path) -> int:
    from unfold_towel.configs.cell import load_cell
    from unfold_towel.robots.sim.dataset import prepare_output, write_frame
    from unfold_towel.robots.sim.sources import SOURCES, simulated_frame

    if source not in SOURCES:
        print(
            f"unfold-towel: unknown --source '{source}'; expected one of {', '.join(SOURCES)}",
            file=sys.stderr,
        )
        return EXIT_USAGE
    if count <= 0:
        print("unfold-towel: --count must be positive", file=sys.stderr)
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
