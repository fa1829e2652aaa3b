"""The unfolding job from the command line: exit codes, and the report written whole."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml
from unfold_towel.tasks.cli import main

from tests.conftest import ROBOT_YAML


def _cell(tmp_path: Path, sim: dict[str, Any]) -> Path:
    data = yaml.safe_load(ROBOT_YAML.read_text())
    data["sim"] = {"towel_size_m": [0.5, 0.4], "towel_spacing_m": 0.05, **sim}
    data["task"] = {"settle_s": 1.0}
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))  # joint order is chain order
    return path


def test_a_dead_camera_exits_3_and_the_report_is_written_whole(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = _cell(tmp_path, {"faults": [{"kind": "camera_timeout", "count": 5}]})
    report = tmp_path / "report"
    assert main(["--config", str(config), "--seed", "7", "--report", str(report)]) == 3
    summary = json.loads((report / "summary.json").read_text())
    assert summary["result"] == "aborted"
    assert summary["exit_code"] == 3
    assert [t["to"] for t in summary["transitions"]] == ["capture", "capture", "capture", "aborted"]
    assert "no frame within" in summary["reason"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cell.yaml", "report"]  # no staging
    err = capsys.readouterr().err
    assert "capture -> aborted" in err


def test_a_run_writes_each_step_of_its_report(tmp_path: Path) -> None:
    config = _cell(tmp_path, {})
    report = tmp_path / "report"
    code = main(
        ["--config", str(config), "--seed", "7", "--max-regrasps", "0", "--report", str(report)]
    )
    summary = json.loads((report / "summary.json").read_text())
    assert code == summary["exit_code"] == (0 if summary["result"] == "done" else 1)
    first = report / "step_01"
    for name in ("depth.png", "camera.yaml", "perception.png", "topology.png", "inference.json"):
        assert (first / name).is_file(), name
    outcome = json.loads((first / "outcome.json").read_text())
    assert outcome["candidates"]
    plans = list(report.glob("step_*/plan.json"))
    assert plans
    plan = json.loads(plans[0].read_text())
    assert [w["label"] for w in plan["waypoints"]] == ["approach", "pregrasp", "grasp", "retreat"]
    assert len(plan["samples"]["time_s"]) == len(plan["samples"]["position"]) > 10


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--max-regrasps", "-1"], "--max-regrasps: must be 0 or more"),
        (["--report", "EXISTING"], "exists and is not empty"),
    ],
)
def test_bad_job_arguments_exit_2_before_anything_moves(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], arguments: list[str], message: str
) -> None:
    existing = tmp_path / "existing"
    existing.mkdir()
    (existing / "keep.txt").write_text("mine")
    arguments = [str(existing) if a == "EXISTING" else a for a in arguments]
    assert main(["--config", str(ROBOT_YAML), *arguments]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert message in err[0]
    assert (existing / "keep.txt").read_text() == "mine"


def test_a_bad_fault_in_the_config_names_the_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = _cell(tmp_path, {"faults": [{"kind": "gremlins"}]})
    assert main(["--config", str(config)]) == 2
    err = capsys.readouterr().err
    assert "sim.faults.0.kind" in err
