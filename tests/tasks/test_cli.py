from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from unfold_towel.tasks.cli import main

from tests.conftest import ROBOT_YAML


def test_check_prints_the_cell_summary(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--config", str(ROBOT_YAML), "--check"]) == 0
    out = capsys.readouterr().out
    for needle in (
        "cell: dual-ur5 (backend: sim",
        "arm left:",
        "arm right:",
        "left_elbow_joint",
        "camera asus_xtion: 640x480",
        "hold: gripper left",
    ):
        assert needle in out


def test_bad_config_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = yaml.safe_load(ROBOT_YAML.read_text())
    data["planning"]["approach_distance"] = 0.2
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert main(["--config", str(path), "--check"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(
        "unfold-towel: config error: planning.approach_distance: unknown key"
    )
    assert "Traceback" not in captured.err


def test_missing_config_file(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--config", "/nonexistent/cell.yaml", "--check"]) == 2
    assert "cannot read config file" in capsys.readouterr().err


def test_bench_arms_prints_json_last(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "arms", "--count", "3", "--seed", "1", "--json"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    result = json.loads(last)
    assert set(result) >= {
        "ik_success_rate",
        "median_plan_ms",
        "p95_plan_ms",
        "max_limit_violation",
        "collisions",
    }
    assert 0.0 <= result["ik_success_rate"] <= 1.0
    assert result["max_limit_violation"] == 0.0
    assert result["collisions"] == 0


def test_targets_only_for_the_episode_bench(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "arms", "--count", "3", "--targets", "true"]) == 2
    assert "--targets applies to bench episodes only" in capsys.readouterr().err


def test_simulate_writes_frames_that_read_back(tmp_path: Path) -> None:
    from unfold_towel.robots.sim.dataset import read_frame

    out = tmp_path / "frames"
    assert (
        main(["simulate", "--source", "layered", "--seed", "3", "--count", "2", "--out", str(out)])
        == 0
    )
    assert sorted(p.name for p in out.iterdir()) == ["000000", "000001"]
    frame, truth = read_frame(out / "000001")
    assert frame.depth_m.shape == (480, 640)
    assert truth.source == "layered"


def test_simulate_refuses_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--source", "fluid", "--out", str(tmp_path / "a")]) == 2
    assert "unknown --source 'fluid'" in capsys.readouterr().err
    assert not (tmp_path / "a").exists()
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["simulate", "--source", "layered", "--out", str(blocker / "x")]) == 1
    assert "cannot write to output folder" in capsys.readouterr().err
