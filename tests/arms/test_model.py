from __future__ import annotations

import numpy as np
import pytest
from unfold_towel.arms.cell_urdf import gripper_links
from unfold_towel.arms.collision import CollisionChecker
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import load_cell
from unfold_towel.geometry import invert_pose

from tests.conftest import BAXTER_YAML


def test_one_model_with_prefixed_arms(cell: CellModel) -> None:
    names = list(cell.model.names)[1:]
    assert len(names) == 12
    assert all(n.startswith("left_") for n in names[:6])
    assert all(n.startswith("right_") for n in names[6:])
    for frame in (
        "left_tcp",
        "right_tcp",
        "left_tool0",
        "right_base_link",
        "table",
        "camera_depth_optical_frame",
    ):
        assert cell.model.existFrame(frame)


def test_arm_bases_follow_the_config(cell: CellModel) -> None:
    q = cell.home()
    left = cell.frame_pose(q, "left_base_link")[:3, 3]
    right = cell.frame_pose(q, "right_base_link")[:3, 3]
    assert np.linalg.norm(left - right) == pytest.approx(0.8)


def test_tcp_lies_between_the_fingertips(cell: CellModel) -> None:
    q = cell.home()
    for arm in ("left", "right"):
        tcp_in_base = cell.tcp_pose(q, arm)
        _, finger_a, finger_b = gripper_links(arm)
        a = (invert_pose(tcp_in_base) @ cell.frame_pose(q, finger_a))[:3, 3]
        b = (invert_pose(tcp_in_base) @ cell.frame_pose(q, finger_b))[:3, 3]
        assert np.allclose((a + b)[:2] / 2, 0.0, atol=1e-9)
        assert a[1] == pytest.approx(-b[1])
        assert abs(a[1] - b[1]) > cell.config.arms[arm].gripper.max_opening_m


def test_collision_geometry_covers_links_grippers_and_table(cell: CellModel) -> None:
    names = {obj.name for obj in cell.collision_model.geometryObjects}
    for arm in ("left", "right"):
        assert {f"{arm}_upper_arm_link", f"{arm}_forearm_link", *gripper_links(arm)} <= names
    assert "table" in names


def test_capsules_enclose_the_link_meshes(cell: CellModel) -> None:
    """Every collision-mesh vertex lies inside its capsule: the envelope is conservative."""
    import pinocchio as pin
    from unfold_towel.arms.capsules import enclosing_capsule

    meshes = pin.buildGeomFromUrdfString(cell.model, cell.urdf, pin.COLLISION)
    for obj in meshes.geometryObjects:
        if hasattr(obj.geometry, "vertices"):
            vertices = np.asarray(obj.geometry.vertices())
            capsule = enclosing_capsule(vertices)
            assert np.max(capsule.distance_to(vertices)) <= 1e-9


def test_arm_distance_is_zero_on_the_links_and_grows_off_them(cell: CellModel) -> None:
    """The fingers, a gripper's body and a forearm's axis read 0; a point a metre in front
    of the TCP reads as far as the nearest link; the stand and table are not the arms."""
    q = cell.home()
    tcp = cell.tcp_pose(q, "left")
    _, finger_a, _ = gripper_links("left")
    on = [
        cell.frame_pose(q, finger_a)[:3, 3],
        cell.frame_pose(q, "left_gripper_body")[:3, 3],
        cell.frame_pose(q, "left_forearm_link")[:3, 3],
    ]
    assert np.allclose(cell.arm_distance(q, on), 0.0)
    ahead = tcp[:3, 3] + tcp[:3, 2]  # a metre along the approach, out past the fingers
    distance = cell.arm_distance(q, [ahead])[0]
    assert 0.8 < distance <= 1.0
    table = cell.frame_pose(q, "table")[:3, 3]
    assert cell.arm_distance(q, [table])[0] > 0.1


def test_baxter_loads_through_the_same_path() -> None:
    cell = CellModel.from_config(load_cell(BAXTER_YAML))
    assert [cell.arms[a].dof for a in ("left", "right")] == [7, 7]
    assert cell.nq == 14
    assert cell.model.existFrame("left_tcp")
    assert cell.model.existFrame("right_tcp")
    checker = CollisionChecker(cell)
    assert checker.is_clear(cell.home())
