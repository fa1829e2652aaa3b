"""The real cell's config and bring-up: validation without drivers, and every device
unreachable on loopback giving one line each, with nothing moved."""

from __future__ import annotations

import importlib
import importlib.util
import socket
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from unfold_towel.errors import HardwareError
from unfold_towel.robots import vendor as vendor_module
from unfold_towel.tasks.cli import main

from tests.conftest import REPO

REAL_YAML = REPO / "configs" / "real_cell.yaml"


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _loopback_cell(tmp_path: Path) -> Path:
    """The example real cell with every device on loopback, where nothing listens."""
    data: dict[str, Any] = yaml.safe_load(REAL_YAML.read_text())
    port = _free_port()
    for arm in ("left", "right"):
        data["devices"]["arms"][arm].update(host="127.0.0.1", connect_timeout_s=1.0)
        data["devices"]["grippers"][arm].update(host="127.0.0.1", port=port, connect_timeout_s=1.0)
    for model in data["models"].values():
        model["urdf"] = str(REAL_YAML.parent / model["urdf"])
    path = tmp_path / "loopback.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_the_example_real_cell_validates_and_names_its_drivers(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["--config", str(REAL_YAML), "--check"]) == 0
    out = capsys.readouterr().out
    assert "hold: gripper left reaches its hold pose" in out
    assert "drivers: ur, realsense;" in out


def test_without_the_extras_the_check_says_which_to_install(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    real_find = importlib.util.find_spec
    absent = {"rtde_control", "rtde_receive", "dashboard_client", "pyrealsense2"}
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name: None if name in absent else real_find(name)
    )
    assert main(["--config", str(REAL_YAML), "--check"]) == 0
    assert "missing here: ur, realsense (pip install 'unfold-towel[ur,realsense]')" in (
        capsys.readouterr().out
    )


def test_a_missing_driver_module_names_its_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(name: str) -> Any:
        raise ImportError(f"No module named '{name}'")

    monkeypatch.setattr(importlib, "import_module", refuse)
    with pytest.raises(HardwareError, match=r"pip install 'unfold-towel\[openni\]'"):
        vendor_module.vendor("openni")


def test_bring_up_on_loopback_lists_each_device_unreachable_and_exits_3(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("rtde_receive", reason="ur_rtde not installed: pip install '.[ur]'")
    config = _loopback_cell(tmp_path)
    assert main(["--config", str(config), "--check", "--connect"]) == 3
    out = capsys.readouterr().out
    rows = out[out.index("device  ") :].splitlines()[1:]
    assert [row.split("  ")[0] for row in rows] == [
        "left arm (UR, RTDE)",
        "left gripper (Robotiq URCap)",
        "right arm (UR, RTDE)",
        "right gripper (Robotiq URCap)",
        "camera (realsense)",
    ]
    assert all("cannot reach" in row for row in rows[:4])
    assert "no serial 123456789012 on USB (found: none)" in rows[4]
    assert "127.0.0.1:30004" in rows[0]
    assert "is it powered on" in rows[0]


def test_a_run_on_an_unreachable_real_cell_is_a_hardware_fault_before_anything_moves(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("rtde_receive", reason="ur_rtde not installed: pip install '.[ur]'")
    assert main(["--config", str(_loopback_cell(tmp_path))]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "unfold-towel: hardware fault: cannot reach the left UR controller at 127.0.0.1 on port "
        "30004 within 1 s (Error: Could not connect to: 127.0.0.1 at 30004, verify the IP): is "
        "it powered on, on this network, and the pendant in remote control?"
    ]


def test_bring_up_reads_every_reachable_device_and_moves_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Arms behind a recording stand-in for ur_rtde, grippers on a stand-in URCap server
    on loopback, and a camera frame from the RealSense software device's conversion."""
    from types import SimpleNamespace

    from unfold_towel.robots import real, ur_arm

    from tests.robots.test_realsense import _push, _software_camera
    from tests.robots.test_robotiq import URCap
    from tests.robots.test_ur_arm import FakeController

    controller = FakeController()
    modules = {
        "rtde_receive": SimpleNamespace(RTDEReceiveInterface=lambda host, hz: controller),
        "rtde_control": SimpleNamespace(RTDEControlInterface=lambda host, hz: controller),
        "dashboard_client": SimpleNamespace(
            DashboardClient=lambda host, port: SimpleNamespace(
                connect=lambda timeout_ms: None,
                isInRemoteControl=lambda: True,
                disconnect=lambda: None,
            )
        ),
    }
    monkeypatch.setattr(ur_arm, "vendor", modules.__getitem__)
    device, sensor, (syncer, profile) = _software_camera([0.0] * 5)
    from unfold_towel.robots.realsense import RealSenseCamera

    def software_camera(*args: Any) -> RealSenseCamera:
        _push(sensor, profile, np.full((48, 64), 6000, dtype=np.uint16), 5.0)
        return RealSenseCamera(syncer, np.eye(4), "cam")

    monkeypatch.setattr(real, "open_camera", software_camera)
    server = URCap()
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        data: dict[str, Any] = yaml.safe_load(_loopback_cell(tmp_path).read_text())
        for arm in ("left", "right"):
            data["devices"]["grippers"][arm]["port"] = server.server_address[1]
        config = tmp_path / "reachable.yaml"
        config.write_text(yaml.safe_dump(data, sort_keys=False))
        assert main(["--config", str(config), "--check", "--connect"]) == 0
    finally:
        server.shutdown()
        server.server_close()
    out = capsys.readouterr().out
    assert out.count("ready, remote control, joints [0.0, -1.9, 1.9, -1.57, -1.57, 0.0] rad") == 2
    assert out.count("not activated, holding: False") == 2
    assert "streaming 64x48, fx 57.0 fy 57.5, 3072 px with depth, depth 1.500 to 1.500 m" in out
    assert controller.commands == []  # read, never commanded
    assert not any(line.startswith("SET") for line in server.lines)
    del device
