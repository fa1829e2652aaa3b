"""``unfold-towel infer`` and ``bench topology`` from a user's side: files in, files out."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from unfold_towel.configs.cell import CellConfig
from unfold_towel.tasks.cli import main
from unfold_towel.tasks.topology_bench import run_topology_bench


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("frames")
    assert main(["simulate", "--source", "layered", "--seed", "20", "--out", str(out)]) == 0
    return out / "000000"


def _infer(folder: Path, out: Path, *extra: str, camera: Path | None = None) -> int:
    return main(
        [
            "infer",
            "--depth",
            str(folder / "depth.png"),
            "--camera",
            str(camera or folder / "camera.yaml"),
            "--out",
            str(out),
            *extra,
        ]
    )


def test_infer_writes_the_documented_result(recorded: Path, tmp_path: Path) -> None:
    out, png = tmp_path / "result.json", tmp_path / "result.png"
    assert _infer(recorded, out, "--debug-png", str(png)) == 0
    result = json.loads(out.read_text())
    assert result["schema_version"] == 1
    assert len(result["layers"]) >= 2
    assert sum(layer["diagonal"] for layer in result["layers"]) == 1
    best = result["configurations"][0]
    assert best["rank"] == 1
    assert {p["how"] for p in best["placements"]} <= {
        "diagonal",
        "folding_axis",
        "continues",
        "as_hung",
        "mirrored",
        "attached",
    }
    assert set(result["edge_labels"].values()) <= {"upper", "left", "right", "lower", "fold"}
    grasp = result["grasp"]
    assert set(grasp) >= {"pixel", "point_camera_m", "approach", "towel_coords_m", "confidence"}
    truth = json.loads((recorded / "truth.json").read_text())
    visible = [c["pixel"] for c in truth["corners"] if c["name"] != "held" and c["visible"]]
    assert min(np.hypot(*np.subtract(grasp["pixel"], c)) for c in visible) < 12.0
    assert set(result["time_ms"]) >= {"perception", "topology", "towel_coordinates"}
    width, height = result["towel_size_m"]
    assert sorted(truth["towel_size_m"]) == pytest.approx([width, height], abs=0.02)
    picture = cv2.imread(str(png))
    assert picture is not None
    assert picture.shape == (960, 1280, 3)


def test_infer_grasp_pixel_off_the_towel_fails_and_writes_nothing(
    recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, png = tmp_path / "result.json", tmp_path / "result.png"
    assert _infer(recorded, out, "--grasp-pixel", "30,30", "--debug-png", str(png)) == 1
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0
    assert "no towel in view" in error
    assert not out.exists()
    assert not png.exists()


def test_infer_without_a_camera_pose_needs_the_grasp_pixel(
    recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    camera = yaml.safe_load((recorded / "camera.yaml").read_text())
    del camera["camera_in_base"]
    level = tmp_path / "camera.yaml"
    level.write_text(yaml.safe_dump(camera))
    out = tmp_path / "result.json"
    assert _infer(recorded, out, camera=level) == 2
    assert "--grasp-pixel" in capsys.readouterr().err
    assert not out.exists()
    # Given the pixel, a level camera is assumed: the default cell's camera is level too.
    truth = json.loads((recorded / "truth.json").read_text())
    u, v = truth["gripper_pixel"]
    assert _infer(recorded, out, "--grasp-pixel", f"{u},{v}", camera=level) == 0
    assert json.loads(out.read_text())["grasp"] is not None


def test_bench_topology_beats_its_baselines(config: CellConfig) -> None:
    bench = run_topology_bench(config, "layered", 12, 0)
    assert bench.frames == 12
    assert bench.config_correct_gt_features >= 0.8
    assert bench.config_correct_detected_features >= 0.7
    assert bench.grasp_excess_cm_median < 2.0
    for name in ("lowest_point", "highest_outline", "random_outline"):
        assert bench.baselines[name]["grasp_excess_cm_median"] > bench.grasp_excess_cm_median
    # Not the fourth: the layered generator hangs the neighbouring corners out at the
    # silhouette's widest, so there the widest outline point is the oracle's own pick.
    assert bench.baselines["widest_outline"]["grasp_excess_cm_median"] == 0.0
    assert bench.widest_detected_excess_cm_median < 2.0
    assert set(bench.within_5cm_rate) >= {"oracle", "topology", "widest_detected"}
    # Every corner in view counted once, in one group; on a clean layered hang most of
    # the square ones are corners.
    groups = bench.corner_groups
    assert sum(g["candidates"] for g in groups.values()) >= bench.grasp_frames
    square = [groups[name] for name in ("square_over_cloth", "square_over_background")]
    assert sum(g["within_5cm"] for g in square) >= 0.5 * sum(g["candidates"] for g in square)


def test_infer_towel_out_of_view_fails_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Seed 9's towel hangs past the bottom of the picture: topology refuses it."""
    frames = tmp_path / "frames"
    assert main(["simulate", "--source", "layered", "--seed", "9", "--out", str(frames)]) == 0
    out, png = tmp_path / "result.json", tmp_path / "result.png"
    assert _infer(frames / "000000", out, "--debug-png", str(png)) == 1
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0
    assert "runs out of the image" in error
    assert not out.exists()
    assert not png.exists()
