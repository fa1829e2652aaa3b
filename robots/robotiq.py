"""A Robotiq 2F-85-class gripper through the Robotiq URCap's socket (port 63352).

The protocol is ASCII lines: ``SET VAR value ...`` answered ``ack``, ``GET VAR``
answered ``VAR value``. Variables used: ACT (activate), GTO (go to), POS
(position request, 0 open to 255 closed; read back, where the fingers are), SPE,
FOR (speed, force), STA (3 when activated), PRE (the position request echoed),
OBJ (object detection: 0 moving,
1 stopped by contact while opening, 2 stopped by contact while closing, 3 at the
requested position), FLT (fault code).

``holding()`` is the gripper's own object detection, nothing else: closed and
stopped by contact (OBJ 2). A close that reaches its full stroke (OBJ 3) closed
on nothing, however the task hoped otherwise.

Manual check on a real cell (activates the gripper, opens and closes it once)::

    python -m unfold_towel.robots.robotiq --host 192.168.1.101
"""

from __future__ import annotations

import argparse
import socket
import threading
import time
from dataclasses import dataclass

from unfold_towel.configs.cell import RobotiqDevice
from unfold_towel.errors import HardwareError
from unfold_towel.robots.connect import connect_with_retries, run_manual_check
from unfold_towel.robots.interface import MotionStatus

OPEN, CLOSED = 0, 255
MOVE_TIMEOUT_S = 5.0
ACTIVATE_TIMEOUT_S = 10.0
REPLY_TIMEOUT_S = 2.0


@dataclass
class GripperMotion:
    """A move to ``request``, finished when the gripper reports it stopped."""

    gripper: RobotiqGripper
    request: int
    deadline_s: float
    _status: MotionStatus = MotionStatus.RUNNING
    message: str = ""

    @property
    def status(self) -> MotionStatus:
        if self._status is MotionStatus.RUNNING:
            if self.gripper.get("PRE") == self.request and self.gripper.get("OBJ") != 0:
                self._status = MotionStatus.SUCCEEDED
            elif (fault := self.gripper.get("FLT")) != 0:
                self._status = MotionStatus.FAULTED
                self.message = f"{self.gripper.who} reports fault {fault:#04x}"
            elif time.monotonic() > self.deadline_s:
                self._status = MotionStatus.FAULTED
                self.message = f"{self.gripper.who} did not stop within {MOVE_TIMEOUT_S:g} s"
        return self._status

    def wait(self, timeout_s: float) -> MotionStatus:
        end = time.monotonic() + timeout_s
        while self.status is MotionStatus.RUNNING and time.monotonic() < end:
            time.sleep(0.02)
        return self.status

    def cancel(self) -> None:
        if self._status is MotionStatus.RUNNING:
            self.gripper.set(GTO=0)  # stop where it is
            self._status, self.message = MotionStatus.CANCELLED, "cancelled"


class RobotiqGripper:
    def __init__(self, device: RobotiqDevice, name: str = "") -> None:
        self.device = device
        self.who = f"the {name + ' ' if name else ''}gripper at {device.host}"
        self._lock = threading.Lock()
        self._socket: socket.socket = connect_with_retries(
            lambda: socket.create_connection((device.host, device.port), timeout=1.0),
            self.who,
            device.port,
            device.connect_timeout_s,
            "is the arm's controller on, and the Robotiq URCap installed with its gripper?",
        )
        self._socket.settimeout(REPLY_TIMEOUT_S)
        self._reader = self._socket.makefile("rb")

    def activate(self) -> None:
        """Activate (a once-per-power-up full stroke) unless already active."""
        if self.get("STA") == 3:
            return
        self.set(ACT=0)
        self.set(ACT=1)
        deadline = time.monotonic() + ACTIVATE_TIMEOUT_S
        while self.get("STA") != 3:
            if time.monotonic() > deadline:
                raise HardwareError(f"{self.who} did not activate within {ACTIVATE_TIMEOUT_S:g} s")
            time.sleep(0.1)

    # --- the Gripper protocol -------------------------------------------------------

    def open(self) -> GripperMotion:
        return self._move(OPEN)

    def close(self) -> GripperMotion:
        return self._move(CLOSED)

    def holding(self) -> bool:
        return self.get("OBJ") == 2

    def opening_m(self) -> float:
        """POS read back is where the fingers are, not the request (PRE echoes that):
        the gap falls linearly from the stroke at 0 to none at ``touching_count``."""
        device = self.device
        closed = min(max(self.get("POS"), 0), device.touching_count)
        return device.stroke_m * (1.0 - closed / device.touching_count)

    # --- the wire -------------------------------------------------------------------

    def _move(self, position: int) -> GripperMotion:
        self.set(POS=position, SPE=self.device.speed, FOR=self.device.force, GTO=1)
        return GripperMotion(self, position, time.monotonic() + MOVE_TIMEOUT_S)

    def set(self, **values: int) -> None:
        line = "SET " + " ".join(f"{k} {v}" for k, v in values.items())
        reply = self._ask(line)
        if reply != "ack":
            raise HardwareError(f"{self.who} refused '{line}': answered '{reply}'")

    def get(self, variable: str) -> int:
        reply = self._ask(f"GET {variable}")
        name, _, value = reply.partition(" ")
        if name != variable or not value.strip().lstrip("-").isdigit():
            raise HardwareError(f"{self.who}: asked {variable}, got '{reply}'")
        return int(value)

    def _ask(self, line: str) -> str:
        with self._lock:
            try:
                self._socket.sendall(line.encode("ascii") + b"\n")
                reply = self._reader.readline()
            except OSError as error:
                raise HardwareError(f"{self.who}: connection lost ({error})") from None
        if not reply:
            raise HardwareError(f"{self.who} closed the connection")
        return reply.decode("ascii", "replace").strip()

    def disconnect(self) -> None:
        self._reader.close()
        self._socket.close()


def _manual_check() -> None:
    parser = argparse.ArgumentParser(description="activate, open and close a Robotiq gripper")
    parser.add_argument("--host", required=True)
    parser.add_argument("--port", type=int, default=63352)
    args = parser.parse_args()
    gripper = RobotiqGripper(RobotiqDevice(host=args.host, port=args.port))
    try:
        gripper.activate()
        for what, motion in (("open", gripper.open), ("close", gripper.close)):
            status = motion().wait(MOVE_TIMEOUT_S)
            print(f"{what}: {status.value}; holding: {gripper.holding()}")
    finally:
        gripper.disconnect()


if __name__ == "__main__":
    run_manual_check(_manual_check)
