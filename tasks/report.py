"""The run's report folder: per step what was seen, inferred, planned and what came of it.

The folder is built beside its final name and renamed into place at the end,
aborted runs included, so it is either there whole or not at all.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from unfold_towel.arms.grasp_plan import GraspPlan
from unfold_towel.errors import ConfigError
from unfold_towel.perception.debug_image import draw_features
from unfold_towel.robots.sim.dataset import camera_dict, depth_millimetres
from unfold_towel.tasks.outputs import check_writable_parent, png_bytes
from unfold_towel.tasks.records import Outcome, StepRecord, summary
from unfold_towel.topology.debug_image import draw_topology
from unfold_towel.topology.figures import layers_figure, layout_figure

PLAN_RATE_HZ = 50.0


def check_report_folder(folder: Path) -> None:
    """Refuse, before anything moves, a folder that would be overwritten or cannot be made."""
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise ConfigError("--report", f"{folder} exists and is not empty; name a new folder")
    check_writable_parent(folder, "--report")


def write_report(
    folder: Path, outcome: Outcome, seed: int | None, preview_html: bytes | None = None
) -> None:
    """The report; ``preview_html``, the exported meshcat preview, goes in as
    ``preview.html``."""
    parent = folder.absolute().parent
    staging = Path(tempfile.mkdtemp(dir=parent, prefix=f".{folder.name}-"))
    try:
        for step in outcome.steps:
            _write_step(staging / f"step_{step.index:02d}", step)
        (staging / "summary.json").write_text(json.dumps(summary(outcome, seed), indent=1) + "\n")
        if preview_html is not None:
            (staging / "preview.html").write_bytes(preview_html)
        staging.chmod(0o755)
        if folder.exists():
            folder.rmdir()  # checked empty before the run
        os.replace(staging, folder)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _write_step(folder: Path, step: StepRecord) -> None:
    folder.mkdir()
    for name, frame in (
        ("depth", step.frame),
        ("taut", step.taut_frame),
        ("spread", step.spread_frame),
    ):
        if frame is not None:
            (folder / f"{name}.png").write_bytes(png_bytes(depth_millimetres(frame)))
    if step.frame is not None:
        (folder / "camera.yaml").write_text(
            yaml.safe_dump(camera_dict(step.frame), sort_keys=False)
        )
    if step.inference is not None and step.frame is not None:
        inference = step.inference
        result = inference.result
        target = None if result.grasp is None else result.grasp.pixel
        pictures = {
            "perception.png": draw_features(step.frame.depth_m, inference.features, target),
            "layers.png": layers_figure(step.frame.depth_m, result.analysis, result.grasp),
            "layout.png": layout_figure(result.analysis, result.grasp),
            "topology.png": draw_topology(step.frame.depth_m, result, inference.towel_xy_m),
        }
        for name, picture in pictures.items():
            (folder / name).write_bytes(png_bytes(picture))
        (folder / "inference.json").write_text(json.dumps(inference.result.to_dict(), indent=1))
    if step.plan is not None:
        (folder / "plan.json").write_text(json.dumps(_plan_dict(step.plan), indent=1))
    outcome: dict[str, Any] = {
        "phase": step.phase,
        "outcome": step.outcome,
        "candidates": [
            {
                "point_in_base_m": np.round(c.point_in_base, 4).tolist(),
                "corner_distance_m": c.corner_distance_m,
                "source": c.source,
                "handover": c.handover,
            }
            for c in step.candidates
        ],
        "spread_check": None if step.spread is None else asdict(step.spread),
    }
    (folder / "outcome.json").write_text(json.dumps(outcome, indent=1))


def _plan_dict(plan: GraspPlan) -> dict[str, Any]:
    samples = plan.trajectory.sample(PLAN_RATE_HZ)
    return {
        "arm": plan.arm,
        "joint_names": list(plan.trajectory.joint_names),
        "duration_s": plan.trajectory.duration_s,
        "waypoints": [
            {
                "label": w.label,
                "position_in_base_m": np.round(w.pose.position_in_base, 4).tolist(),
                "approach_in_base": np.round(w.pose.approach_in_base, 4).tolist(),
            }
            for w in plan.waypoints
        ],
        "segments": [
            {"label": s.label, "duration_s": s.duration_s, "goal": s.goal.tolist()}
            for s in plan.trajectory.segments
        ],
        "samples": {
            "rate_hz": PLAN_RATE_HZ,
            "time_s": np.round(samples.time_s, 4).tolist(),
            "position": np.round(samples.position, 5).tolist(),
        },
        "stage_ms": plan.stage_ms,
    }
