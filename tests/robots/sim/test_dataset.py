"""The dataset format: exact round trip, and never half a frame on disk."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from unfold_towel.configs.cell import CellConfig
from unfold_towel.robots.sim import dataset
from unfold_towel.robots.sim.layered import layered_frame


def test_round_trip_is_exact(config: CellConfig, tmp_path: Path) -> None:
    sim = layered_frame(config, 7)
    folder = dataset.write_frame(tmp_path, 0, sim.frame, sim.truth)
    frame, truth = dataset.read_frame(folder)
    np.testing.assert_array_equal(frame.depth_m, sim.frame.depth_m)
    np.testing.assert_array_equal(frame.camera_in_base, sim.frame.camera_in_base)
    assert frame.intrinsics == sim.frame.intrinsics
    np.testing.assert_array_equal(truth.towel_ab, sim.truth.towel_ab)
    assert truth.corners == sim.truth.corners
    np.testing.assert_array_equal(truth.junctions, sim.truth.junctions)
    for a, b in zip(truth.edges, sim.truth.edges, strict=True):
        np.testing.assert_array_equal(a.pixels, b.pixels)
        assert a.kind == b.kind
    assert sorted(p.name for p in folder.iterdir()) == [
        "camera.yaml", "depth.png", "preview.png", "towel_ab.npz", "truth.json",
    ]  # fmt: skip


def test_failed_write_leaves_nothing(
    config: CellConfig, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    sim = layered_frame(config, 8)

    def broken(*_: object) -> np.ndarray:
        raise OSError("disk full")

    monkeypatch.setattr(dataset, "preview", broken)
    with pytest.raises(OSError, match="disk full"):
        dataset.write_frame(tmp_path, 0, sim.frame, sim.truth)
    assert list(tmp_path.iterdir()) == []


def test_unwritable_output_is_refused_up_front(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(dataset.DatasetError, match="cannot write to output folder"):
        dataset.prepare_output(blocker / "out")
