"""Compose one URDF for the whole cell from its config.

Pinocchio and placo both read URDF, so writing the cell once as URDF text
(prefixed robot instances, grippers, table, camera frame) gives every consumer
the same model, with frame names they agree on. Joints that no arm drives are
fixed, so the model's configuration vector is exactly the arms' joints.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from unfold_towel.configs.cell import ArmConfig, CellConfig, GripperConfig, Origin, resolve_uri
from unfold_towel.errors import ConfigError

_NAMED_REFS = {"parent": "link", "child": "link", "mimic": "joint"}


def tcp_frame(arm: str) -> str:
    return f"{arm}_tcp"


def gripper_links(arm: str) -> tuple[str, str, str]:
    return f"{arm}_gripper_body", f"{arm}_finger_a", f"{arm}_finger_b"


TABLE_LINK = "table"
_FINGERTIP_BEYOND_TCP_M = 0.005


def compose_cell_urdf(config: CellConfig) -> str:
    """The cell as URDF text, mesh paths made absolute so no package path is needed."""
    driven = {joint for arm in config.arms.values() for joint in arm.joints}
    robot = ET.Element("robot", name=config.name)
    ET.SubElement(robot, "link", name=config.base_frame)
    seen_joints: set[str] = set()
    links_by_model: dict[str, set[str]] = {}
    for model_name, model in config.models.items():
        tree = ET.parse(model.urdf)
        root_link, links = _append_instance(
            robot, tree.getroot(), model.prefix, Path(model.urdf).parent, driven, seen_joints
        )
        links_by_model[model_name] = links
        _fixed_joint(robot, f"{model.prefix}mount", config.base_frame, root_link, model.mount)
    for arm_name, arm in config.arms.items():
        _check_arm(arm_name, arm, links_by_model[arm.model], seen_joints)
        _append_gripper(robot, arm_name, arm)
    missing = sorted(driven - seen_joints)
    if missing:
        raise ConfigError("arms", f"joints not found in any model's URDF: {', '.join(missing)}")
    _append_table(robot, config)
    ET.SubElement(robot, "link", name=config.camera.frame_id)
    _fixed_joint(
        robot,
        f"{config.camera.frame_id}_joint",
        config.base_frame,
        config.camera.frame_id,
        config.camera.pose_in_base,
    )
    ET.indent(robot)
    return ET.tostring(robot, encoding="unicode")


def _append_instance(
    robot: ET.Element,
    source: ET.Element,
    prefix: str,
    folder: Path,
    driven: set[str],
    seen_joints: set[str],
) -> tuple[str, set[str]]:
    children: set[str] = set()
    links: set[str] = set()
    for element in source:
        if element.tag not in ("link", "joint", "material"):
            continue  # gazebo, transmission and ros2_control blocks mean nothing here
        element = _copy(element)
        element.set("name", prefix + element.get("name", ""))
        for tag, _kind in _NAMED_REFS.items():
            for ref in element.iter(tag):
                if tag == "mimic":
                    ref.set("joint", prefix + ref.get("joint", ""))
                else:
                    ref.set("link", prefix + ref.get("link", ""))
        for material in element.iter("material"):
            if material is not element and material.get("name"):
                material.set("name", prefix + material.get("name", ""))
        for mesh in element.iter("mesh"):
            mesh.set("filename", str(resolve_uri(mesh.get("filename", ""), folder)))
        if element.tag == "link":
            links.add(element.get("name", ""))
        if element.tag == "joint":
            name = element.get("name", "")
            seen_joints.add(name)
            child = element.find("child")
            children.add(child.get("link", "") if child is not None else "")
            if name not in driven and element.get("type") != "fixed":
                element.set("type", "fixed")
                for tag in ("limit", "mimic", "axis", "dynamics", "safety_controller"):
                    for sub in element.findall(tag):
                        element.remove(sub)
        robot.append(element)
    roots = sorted(links - children)
    if len(roots) != 1:
        raise ConfigError(
            "models",
            f"URDF with prefix '{prefix}' has {len(roots)} root links "
            f"({', '.join(roots)}); expected one",
        )
    return roots[0], links


def _check_arm(name: str, arm: ArmConfig, links: set[str], joints: set[str]) -> None:
    for key in ("base_link", "flange_link"):
        link = getattr(arm, key)
        if link not in links:
            raise ConfigError(
                f"arms.{name}.{key}",
                f"link '{link}' is not in model "
                f"'{arm.model}' (links: {', '.join(sorted(links)[:12])}...)",
            )
    for joint in arm.joints:
        if joint not in joints:
            raise ConfigError(
                f"arms.{name}.joints.{joint}", f"joint not in model '{arm.model}' URDF"
            )


def gripper_boxes(
    gripper: GripperConfig, opening_m: float
) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """(size, centre in the flange frame) of the body and both fingers at ``opening_m``.

    One description for the collision model (fingers fully open, the
    conservative envelope) and the simulated camera (fingers as they are).
    """
    tcp_z = gripper.tcp_in_flange.xyz[2]
    body_depth = gripper.body_size_m[2]
    finger_size = (gripper.finger_size_m[0], gripper.finger_size_m[1], gripper.finger_length_m)
    z = tcp_z + _FINGERTIP_BEYOND_TCP_M - gripper.finger_length_m / 2
    y = (opening_m + gripper.finger_size_m[1]) / 2
    return [
        (gripper.body_size_m, (0.0, 0.0, body_depth / 2)),
        (finger_size, (0.0, y, z)),
        (finger_size, (0.0, -y, z)),
    ]


def _append_gripper(robot: ET.Element, arm: str, config: ArmConfig) -> None:
    """Body, two fingers at full opening (the conservative envelope) and the TCP frame."""
    gripper = config.gripper
    body_link, finger_a, finger_b = gripper_links(arm)
    body, finger_a_box, finger_b_box = gripper_boxes(gripper, gripper.max_opening_m)
    _box_link(robot, body_link, body[0], body[1])
    _fixed_joint(robot, f"{body_link}_joint", config.flange_link, body_link, Origin())
    for finger, (size, centre) in ((finger_a, finger_a_box), (finger_b, finger_b_box)):
        _box_link(robot, finger, size, (0.0, 0.0, 0.0))
        _fixed_joint(robot, f"{finger}_joint", config.flange_link, finger, Origin(xyz=centre))
    ET.SubElement(robot, "link", name=tcp_frame(arm))
    _fixed_joint(
        robot, f"{tcp_frame(arm)}_joint", config.flange_link, tcp_frame(arm), gripper.tcp_in_flange
    )


def _append_table(robot: ET.Element, config: CellConfig) -> None:
    table = config.table
    size = (
        table.x_range_m[1] - table.x_range_m[0],
        table.y_range_m[1] - table.y_range_m[0],
        table.height_m,
    )
    centre = (sum(table.x_range_m) / 2, sum(table.y_range_m) / 2, table.height_m / 2)
    _box_link(robot, TABLE_LINK, size, (0.0, 0.0, 0.0))
    _fixed_joint(robot, f"{TABLE_LINK}_joint", config.base_frame, TABLE_LINK, Origin(xyz=centre))


def _box_link(
    robot: ET.Element,
    name: str,
    size: tuple[float, float, float],
    centre: tuple[float, float, float],
) -> None:
    link = ET.SubElement(robot, "link", name=name)
    for tag in ("visual", "collision"):
        element = ET.SubElement(link, tag)
        ET.SubElement(element, "origin", xyz=_fmt(centre), rpy="0 0 0")
        geometry = ET.SubElement(element, "geometry")
        ET.SubElement(geometry, "box", size=_fmt(size))


def _fixed_joint(robot: ET.Element, name: str, parent: str, child: str, origin: Origin) -> None:
    joint = ET.SubElement(robot, "joint", name=name, type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    ET.SubElement(joint, "origin", xyz=_fmt(origin.xyz), rpy=_fmt(origin.rpy))


def _fmt(values: tuple[float, ...]) -> str:
    return " ".join(repr(float(v)) for v in values)


def _copy(element: ET.Element) -> ET.Element:
    return ET.fromstring(ET.tostring(element))
