"""``unfold-towel --config CELL.yaml``: one unfolding run on the configured cell.

Wires the rooms: the cell model and planner (arms), the cell's devices
(robots), the state machine (tasks); prints each transition as it happens and
writes the report, whole, however the run ends.
"""

from __future__ import annotations

import sys
from pathlib import Path

from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import load_cell
from unfold_towel.robots.factory import open_cell
from unfold_towel.tasks.records import Outcome
from unfold_towel.tasks.report import check_report_folder, write_report
from unfold_towel.tasks.states import Transition
from unfold_towel.tasks.unfold import UnfoldTask


def run_job(config_path: Path, seed: int, max_regrasps: int | None, report: Path | None) -> Outcome:
    config = load_cell(config_path)
    if report is not None:
        check_report_folder(report)
    model = CellModel.from_config(config)
    planner = GraspPlanner(model)
    cell = open_cell(config, planner, seed)
    task = UnfoldTask(config, model, planner, cell, max_regrasps, on_transition=_progress)
    outcome: Outcome | None = None
    try:
        outcome = task.run()
    finally:
        if outcome is None:  # an unexpected error: leave the cell safe before it propagates
            cell.stop()
    if report is not None:
        write_report(report, outcome, seed)
    print(
        f"unfold-towel: {outcome.state.value} after {len(outcome.steps)} steps, "
        f"{outcome.regrasps} regrasps, {outcome.duration_s:.1f} s: {outcome.reason}"
    )
    return outcome


def _progress(transition: Transition) -> None:
    print(
        f"[{transition.time_s:7.2f} s] step {transition.step:>2}  "
        f"{transition.source.value:>8} -> {transition.target.value:<12} {transition.reason}",
        file=sys.stderr,
        flush=True,
    )
