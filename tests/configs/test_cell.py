from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import load_cell
from unfold_towel.errors import ConfigError

from tests.conftest import ROBOT_YAML


def _raw() -> dict[str, Any]:
    data = yaml.safe_load(ROBOT_YAML.read_text())
    assert isinstance(data, dict)
    return data


def _write(tmp_path: Path, data: dict[str, Any]) -> Path:
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _error(tmp_path: Path, data: dict[str, Any]) -> str:
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as caught:
        CellModel.from_config(load_cell(path))
    message = str(caught.value)
    assert "\n" not in message
    return message


def test_default_cell_loads_with_its_facts() -> None:
    config = load_cell(ROBOT_YAML)
    assert config.backend == "sim"
    mounts = [model.mount.xyz for model in config.models.values()]
    assert abs(mounts[0][1] - mounts[1][1]) == pytest.approx(0.8)
    k = config.camera.camera_info.intrinsics
    assert (k.width_in_pixels, k.height_in_pixels) == (640, 480)
    assert k.fx_in_pixels == k.fy_in_pixels == pytest.approx(570.3)
    assert Path(config.models["left"].urdf).is_file()


def test_unknown_key_names_path_and_valid_keys(tmp_path: Path) -> None:
    data = _raw()
    data["camera"]["focal"] = 3
    message = _error(tmp_path, data)
    assert message.startswith("camera.focal: unknown key")
    assert "pose_in_base" in message


def test_missing_field(tmp_path: Path) -> None:
    data = _raw()
    del data["hold"]["tcp_in_base"]
    assert _error(tmp_path, data) == "hold.tcp_in_base: required key is missing"


def test_wrong_type(tmp_path: Path) -> None:
    data = _raw()
    data["table"]["height_m"] = "high"
    message = _error(tmp_path, data)
    assert message.startswith("table.height_m: ")
    assert "number" in message
    assert "'high'" in message


def test_negative_velocity_limit(tmp_path: Path) -> None:
    data = _raw()
    data["arms"]["left"]["joints"]["left_elbow_joint"]["velocity"] = -1.0
    message = _error(tmp_path, data)
    assert message.startswith("arms.left.joints.left_elbow_joint.velocity: ")
    assert "greater than 0" in message


def test_position_limit_beyond_urdf(tmp_path: Path) -> None:
    data = _raw()
    data["arms"]["right"]["joints"]["right_elbow_joint"]["position"] = [-4.0, 4.0]
    message = _error(tmp_path, data)
    assert message.startswith("arms.right.joints.right_elbow_joint.position: ")
    assert "exceeds the URDF's limits" in message


def test_reversed_position_limit(tmp_path: Path) -> None:
    data = _raw()
    data["arms"]["right"]["joints"]["right_elbow_joint"]["position"] = [1.0, -1.0]
    assert "lower < upper" in _error(tmp_path, data)


def test_home_outside_limits(tmp_path: Path) -> None:
    data = _raw()
    data["arms"]["left"]["home"][2] = 3.1
    message = _error(tmp_path, data)
    assert message.startswith("arms.left: home value 3.1 of left_elbow_joint")


def test_missing_urdf(tmp_path: Path) -> None:
    data = _raw()
    data["models"]["right"]["urdf"] = "robots/nowhere.urdf"
    message = _error(tmp_path, data)
    assert message.startswith("models.right.urdf: URDF not found: ")
    assert str(tmp_path / "robots" / "nowhere.urdf") in message


def test_unknown_joint(tmp_path: Path) -> None:
    data = _raw()
    joints = data["arms"]["left"]["joints"]
    joints["left_elbow"] = joints.pop("left_elbow_joint")
    assert _error(tmp_path, data).startswith("arms.left.joints.left_elbow: joint not in model")


def test_invalid_yaml(tmp_path: Path) -> None:
    path = tmp_path / "cell.yaml"
    path.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match=r"is not valid YAML at line 2"):
        load_cell(path)


def test_camera_matrix_must_be_pinhole(tmp_path: Path) -> None:
    data = _raw()
    data["camera"]["camera_info"]["camera_matrix"]["data"][8] = 2.0
    assert _error(tmp_path, data).startswith("camera.camera_info.camera_matrix: expected")
