"""``unfold-towel features`` and ``bench perception`` from a user's side: files in, files out."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from unfold_towel.perception.features import TowelFeatures
from unfold_towel.tasks.cli import main


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One simulated frame on disk, as a recording from a cell would be."""
    out = tmp_path_factory.mktemp("frames")
    assert main(["simulate", "--source", "layered", "--seed", "8", "--out", str(out)]) == 0
    return out / "000000"


def _run(folder: Path, out: Path, *extra: str) -> int:
    return main(
        [
            "features",
            "--depth",
            str(folder / "depth.png"),
            "--camera",
            str(folder / "camera.yaml"),
            "--out",
            str(out),
            *extra,
        ]
    )


def test_features_writes_json_and_a_picture(recorded: Path, tmp_path: Path) -> None:
    out, png = tmp_path / "features.json", tmp_path / "features.png"
    assert _run(recorded, out, "--debug-png", str(png)) == 0
    features = TowelFeatures.from_dict(json.loads(out.read_text()))
    truth = json.loads((recorded / "truth.json").read_text())
    assert len(features.edges) >= 6
    assert len(features.junctions) >= 4
    assert np.allclose(features.grasp_pixel, truth["gripper_pixel"], atol=0.5)
    picture = cv2.imread(str(png))
    assert picture is not None
    assert picture.shape == (960, 1280, 3)
    # Edges are drawn in their class colours, not just grey depth.
    assert (np.ptp(picture.reshape(-1, 3), axis=1) > 100).sum() > 1000


def test_features_with_a_grasp_pixel_given(recorded: Path, tmp_path: Path) -> None:
    out = tmp_path / "features.json"
    assert _run(recorded, out, "--grasp-pixel", "319.5,92.3") == 0
    assert json.loads(out.read_text())["grasp_pixel"] == [319.5, 92.3]


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("empty", "depth image is empty"),
        ("camera_size", "pixels but the intrinsics describe"),
        ("grasp_outside", "grasp pixel (700.0, 10.0) is outside"),
        ("camera_missing", "cannot read camera file"),
        ("camera_key", "camera_info.image_width: Field required"),
        ("picture_folder", "folder"),
    ],
)
def test_bad_input_is_one_line_exit_1_and_writes_nothing(
    recorded: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    damage: str,
    message: str,
) -> None:
    folder = tmp_path / "frame"
    folder.mkdir()
    depth = cv2.imread(str(recorded / "depth.png"), cv2.IMREAD_UNCHANGED)
    assert depth is not None
    camera = yaml.safe_load((recorded / "camera.yaml").read_text())
    extra: list[str] = []
    if damage == "empty":
        depth[:] = 0
    if damage == "camera_size":
        info = camera["camera_info"]
        info["image_width"], info["image_height"] = 320, 240
        info["camera_matrix"]["data"][2] = 159.5
        info["camera_matrix"]["data"][5] = 119.5
    if damage == "camera_key":
        camera["camera_info"]["image_widht"] = camera["camera_info"].pop("image_width")
    if damage == "grasp_outside":
        extra = ["--grasp-pixel", "700,10"]
    cv2.imwrite(str(folder / "depth.png"), depth)
    if damage != "camera_missing":
        (folder / "camera.yaml").write_text(yaml.safe_dump(camera))
    out, png = tmp_path / "features.json", tmp_path / "features.png"
    if damage == "picture_folder":
        png = tmp_path / "missing" / "features.png"
    assert _run(folder, out, "--debug-png", str(png), *extra) == 1
    err = capsys.readouterr().err.strip()
    assert message in err
    assert len(err.splitlines()) == 1
    assert not out.exists()
    assert not png.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frame"]  # no staging files left


def test_bench_perception_prints_its_figures(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "perception", "--count", "3", "--seed", "7", "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for key in (
        "edge_recall",
        "edge_precision",
        "junction_recall",
        "junction_precision",
        "frames_all_correct",
        "median_ms",
        "floor_median_ms",
    ):
        assert result[key] >= 0.0
    assert result["frames"] == 3
    assert result["source"] == "layered"
    assert 0.0 < result["floor_median_ms"] < result["median_ms"]


def test_bench_perception_refuses_an_unknown_source(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "perception", "--source", "fluid", "--count", "1"]) == 2
    assert "unknown --source 'fluid'" in capsys.readouterr().err
