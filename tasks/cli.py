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
    bench.add_argument("suite", choices=["arms"])
    bench.add_argument("--count", type=int, default=200)
    bench.add_argument("--seed", type=int, default=0)
    bench.add_argument("--json", action="store_true", help="print one JSON object on the last line")
    bench.add_argument("--config", type=Path, default=None, dest="bench_config")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    config_path = getattr(args, "bench_config", None) or args.config or default_config()
    try:
        if args.command == "bench":
            return _bench(config_path, args.suite, args.count, args.seed, args.json)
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


def _bench(config_path: Path, suite: str, count: int, seed: int, as_json: bool) -> int:
    from unfold_towel.arms.bench import run_arms_bench
    from unfold_towel.arms.model import CellModel
    from unfold_towel.configs.cell import load_cell

    if count <= 0:
        print("unfold-towel: --count must be positive", file=sys.stderr)
        return EXIT_USAGE
    cell = CellModel.from_config(load_cell(config_path))
    result = run_arms_bench(cell, count, seed).as_dict()
    if not as_json:
        for key, value in result.items():
            print(f"{key:>22}: {value}")
    print(json.dumps(result))
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
