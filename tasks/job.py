"""``unfold-towel --config CELL.yaml``: one unfolding run on the configured cell.

Wires the rooms: the cell model and planner (arms), the cell's devices
(robots), the state machine (tasks); prints each transition as it happens,
draws the run in meshcat when asked, and writes the report and the exported
preview, each whole, however the run ends.

A dry run opens no device: it pretends on the simulated cell built from the
config (or on one recorded frame), so it is safe on a real cell's config.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import CellConfig, load_cell
from unfold_towel.errors import ConfigError
from unfold_towel.robots.dry import dry_cell, recorded_cell
from unfold_towel.robots.factory import open_cell, open_sim_cell
from unfold_towel.robots.interface import Cell
from unfold_towel.tasks.observe import TaskObserver
from unfold_towel.tasks.outputs import check_writable_parent, write_all
from unfold_towel.tasks.records import Outcome
from unfold_towel.tasks.report import check_report_folder, write_report
from unfold_towel.tasks.states import Transition
from unfold_towel.tasks.unfold import UnfoldTask


@dataclass(frozen=True)
class JobOptions:
    seed: int = 0
    max_regrasps: int | None = None
    report: Path | None = None
    preview: bool = False
    """Serve the live meshcat preview while the run goes on."""
    preview_html: Path | None = None
    dry_run: bool = False
    frame: Path | None = None
    """A recorded depth PNG to dry-run on instead of the simulated camera."""
    camera: Path | None = None
    """The frame's camera YAML (default: camera.yaml beside the frame)."""


class Progress(TaskObserver):
    """One line per transition on stderr: the state and the step."""

    def transition(self, transition: Transition) -> None:
        print(
            f"[{transition.time_s:7.2f} s] step {transition.step:>2}  "
            f"{transition.source.value:>8} -> {transition.target.value:<12} {transition.reason}",
            file=sys.stderr,
            flush=True,
        )


def run_job(config_path: Path, options: JobOptions) -> Outcome:
    config = load_cell(config_path)
    _check_options(options)
    model = CellModel.from_config(config)
    planner = GraspPlanner(model)
    cell = _open(config, model, planner, options)
    preview = None
    if options.preview or options.preview_html is not None or options.report is not None:
        from unfold_towel.tasks.preview import Preview

        preview = Preview(model, cell)
        if options.preview:
            print(f"unfold-towel: meshcat preview at {preview.url}", flush=True)
    observers: list[TaskObserver] = [Progress()] + ([preview] if preview else [])
    task = UnfoldTask(
        config, model, planner, cell, options.max_regrasps, observers, dry_run=options.dry_run
    )
    outcome: Outcome | None = None
    try:
        outcome = task.run()
    finally:
        if outcome is None:  # an unexpected error: leave the cell safe before it propagates
            cell.stop()
            if preview is not None:
                preview.close()
    wanted = options.report is not None or options.preview_html is not None
    html = preview.html() if preview is not None and wanted else None
    if options.report is not None:
        write_report(options.report, outcome, options.seed, html)
    if options.preview_html is not None and html is not None:
        write_all({options.preview_html: html})
    print(
        f"unfold-towel: {'dry run ' if options.dry_run else ''}{outcome.state.value} after "
        f"{len(outcome.steps)} steps, {outcome.regrasps} regrasps, "
        f"{outcome.duration_s:.1f} s: {outcome.reason}"
    )
    if preview is not None:
        if options.preview and sys.stdin.isatty():
            input(f"unfold-towel: preview still at {preview.url}; press Enter to close it ")
        preview.close()
    return outcome


def _check_options(options: JobOptions) -> None:
    """Refuse, before anything opens, options that cannot all be honoured."""
    if options.max_regrasps is not None and options.max_regrasps < 0:
        raise ConfigError("--max-regrasps", f"must be 0 or more, got {options.max_regrasps}")
    if options.frame is not None and not options.dry_run:
        raise ConfigError("--frame", "a recorded frame can only be dry-run: add --dry-run")
    if options.camera is not None and options.frame is None:
        raise ConfigError("--camera", "gives the camera of --frame; pass --frame too")
    if options.report is not None:
        check_report_folder(options.report)
    if options.preview_html is not None:
        check_writable_parent(options.preview_html, "--preview-html")


def _open(config: CellConfig, model: CellModel, planner: GraspPlanner, options: JobOptions) -> Cell:
    if not options.dry_run:
        return open_cell(config, planner, options.seed)
    if options.frame is None:
        return dry_cell(open_sim_cell(config, planner, options.seed), model, config.safety)
    from unfold_towel.robots.sim.dataset import LEVEL_CAMERA_IN_BASE, read_depth_frame

    camera = options.camera or options.frame.parent / "camera.yaml"
    frame = read_depth_frame(options.frame, camera)
    if np.array_equal(frame.camera_in_base, LEVEL_CAMERA_IN_BASE):
        # The camera file gives no pose: the frame was taken by the configured camera.
        frame = replace(frame, camera_in_base=config.camera.pose_in_base.matrix)
    _, q = planner.holding_configuration()
    positions = {arm: q[model.arms[arm].q_indices] for arm in model.arms}
    return recorded_cell(frame, positions, config.hold.arm, model, config.safety)
