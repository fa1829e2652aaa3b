"""The real cell: two UR arms, two Robotiq grippers and a depth camera, from ``devices``.

Opening connects to every device (each retried until its timeout) and checks
it before the task may command anything; a device that cannot be reached is
one line naming it, its address and the likely cause. :func:`bring_up` is the
same connection without a task: ``unfold-towel --config CELL.yaml --check
--connect`` prints its table; ``python -m unfold_towel.robots.real --config CELL.yaml
--camera-only`` opens just the camera and prints one frame's summary.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from unfold_towel.arms.model import CellModel
from unfold_towel.configs.cell import ArmName, CameraDevice, CellConfig
from unfold_towel.errors import HardwareError
from unfold_towel.geometry import HomogeneousMatrix
from unfold_towel.robots.connect import run_manual_check
from unfold_towel.robots.interface import Arm, Cell, DepthCamera, Gripper
from unfold_towel.robots.safety import GuardedArm

CAPTURE_TIMEOUT_S = 5.0


class WallClock:
    """A real cell's time: monotonic seconds, and sleeping is waiting."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, duration_s: float) -> None:
        time.sleep(max(duration_s, 0.0))


def open_camera(
    device: CameraDevice, camera_in_base: HomogeneousMatrix, frame_id: str
) -> DepthCamera:
    if device.driver == "realsense":
        from unfold_towel.robots.realsense import open_realsense

        return open_realsense(device, camera_in_base, frame_id)
    from unfold_towel.robots.openni import open_openni

    return open_openni(device, camera_in_base, frame_id)


def open_real_cell(config: CellConfig, model: CellModel) -> Cell:
    from unfold_towel.robots.robotiq import RobotiqGripper
    from unfold_towel.robots.ur_arm import URArm

    devices = config.devices
    assert devices is not None  # the config requires it for backend 'real'
    arms: dict[ArmName, Arm] = {}
    grippers: dict[ArmName, Gripper] = {}
    for name in ("left", "right"):
        arm = URArm(name, devices.arms[name])
        problem = arm.fault()
        if problem:
            raise HardwareError(problem)
        arms[name] = GuardedArm(arm, model, config.safety)
        gripper = RobotiqGripper(devices.grippers[name], name)
        gripper.activate()
        grippers[name] = gripper
    camera: DepthCamera = open_camera(
        devices.camera, config.camera.pose_in_base.matrix, config.camera.frame_id
    )
    return Cell(arms, grippers, camera, WallClock(), backend="real")


@dataclass(frozen=True)
class DeviceStatus:
    device: str
    address: str
    status: str
    ok: bool


def bring_up(config: CellConfig) -> list[DeviceStatus]:
    """Connect to each device, read its state, move nothing; one row per device."""
    from unfold_towel.robots.robotiq import RobotiqGripper
    from unfold_towel.robots.ur_arm import URArm

    devices = config.devices
    if devices is None:
        return [
            DeviceStatus("cell", config.backend, "no devices section: nothing to connect", False)
        ]
    rows: list[DeviceStatus] = []

    def probe(device: str, address: str, read: Callable[[], str]) -> None:
        try:
            rows.append(DeviceStatus(device, address, read(), True))
        except HardwareError as error:
            rows.append(DeviceStatus(device, address, str(error), False))

    for name in ("left", "right"):
        arm_device, gripper_device = devices.arms[name], devices.grippers[name]

        def arm_state(name: ArmName = name) -> str:
            arm = URArm(name, devices.arms[name])
            try:
                q = arm.joint_state().position
                problem = arm.fault()
                remote = arm.remote_control()
            finally:
                arm.disconnect()
            if problem:
                raise HardwareError(problem)
            control = "remote control" if remote else "LOCAL control: switch the pendant to remote"
            return f"ready, {control}, joints {np.round(q, 3).tolist()} rad"

        def gripper_state(name: ArmName = name) -> str:
            gripper = RobotiqGripper(devices.grippers[name], name)
            try:
                active = gripper.get("STA") == 3
                held = gripper.holding()
            finally:
                gripper.disconnect()
            return f"{'activated' if active else 'not activated'}, holding: {held}"

        probe(f"{name} arm (UR, RTDE)", f"{arm_device.host}:30004", arm_state)
        probe(
            f"{name} gripper (Robotiq URCap)",
            f"{gripper_device.host}:{gripper_device.port}",
            gripper_state,
        )

    def camera_state() -> str:
        camera = open_camera(devices.camera, np.eye(4), config.camera.frame_id)
        return f"streaming {camera.capture(CAPTURE_TIMEOUT_S).summary()}"

    camera = devices.camera
    probe(f"camera ({camera.driver})", camera.serial or "first found", camera_state)
    return rows


def table(rows: list[DeviceStatus]) -> str:
    widths = [max(len(r.device) for r in rows), max(len(r.address) for r in rows)]
    lines = [f"{'device':<{widths[0]}}  {'address':<{widths[1]}}  status"]
    lines += [f"{r.device:<{widths[0]}}  {r.address:<{widths[1]}}  {r.status}" for r in rows]
    return "\n".join(lines)


def _camera_check() -> None:
    from unfold_towel.configs.cell import load_cell

    parser = argparse.ArgumentParser(description="open the cell's camera, print one frame")
    parser.add_argument("--config", required=True)
    parser.add_argument("--camera-only", action="store_true", required=True)
    config = load_cell(parser.parse_args().config)
    if config.devices is None:
        raise SystemExit(f"{config.name}: no devices section")
    camera = open_camera(config.devices.camera, np.eye(4), config.camera.frame_id)
    print(camera.capture(CAPTURE_TIMEOUT_S).summary())


if __name__ == "__main__":
    run_manual_check(_camera_check)
