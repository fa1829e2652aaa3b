"""The Robotiq driver against a stand-in for the URCap's socket server, on loopback."""

from __future__ import annotations

import socket
import socketserver
import threading
from collections.abc import Iterator

import numpy as np
import pytest
from unfold_towel.configs.cell import RobotiqDevice
from unfold_towel.errors import HardwareError
from unfold_towel.robots.interface import MotionStatus
from unfold_towel.robots.robotiq import CLOSED, RobotiqGripper


class URCap(socketserver.ThreadingTCPServer):
    """The URCap's protocol over a gripper model: moves finish at once; closing stops on
    an object when ``object_between`` (OBJ 2) and at full stroke otherwise (OBJ 3)."""

    allow_reuse_address = True
    daemon_threads = True

    def __init__(self) -> None:
        super().__init__(("127.0.0.1", 0), Handler)
        self.vars = {"ACT": 0, "STA": 0, "GTO": 0, "POS": 0, "PRE": 0, "OBJ": 3, "FLT": 0}
        self.object_between = False
        self.lines: list[str] = []

    def apply(self, values: dict[str, int]) -> None:
        self.vars.update(values)
        if values.get("ACT") == 1:
            self.vars["STA"] = 3
        if self.vars["STA"] == 3 and self.vars["GTO"] == 1:
            self.vars["PRE"] = self.vars["POS"]
            closing = self.vars["POS"] > 100
            self.vars["OBJ"] = 2 if closing and self.object_between else 3


class Handler(socketserver.StreamRequestHandler):
    server: URCap

    def handle(self) -> None:
        for raw in self.rfile:
            line = raw.decode().strip()
            self.server.lines.append(line)
            verb, *words = line.split()
            if verb == "SET":
                self.server.apply(dict(zip(words[::2], map(int, words[1::2]), strict=True)))
                self.wfile.write(b"ack\n")
            else:
                self.wfile.write(f"{words[0]} {self.server.vars[words[0]]}\n".encode())


@pytest.fixture
def urcap() -> Iterator[URCap]:
    server = URCap()
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server
    server.shutdown()
    server.server_close()


def _gripper(server: URCap) -> RobotiqGripper:
    host, port = server.server_address[:2]
    return RobotiqGripper(RobotiqDevice(host=str(host), port=int(port), force=80), "left")


def test_activation_then_a_close_on_cloth_holds_it(urcap: URCap) -> None:
    gripper = _gripper(urcap)
    gripper.activate()
    assert urcap.vars["STA"] == 3
    urcap.object_between = True
    assert gripper.close().wait(2.0) is MotionStatus.SUCCEEDED
    assert gripper.holding()
    assert f"SET POS {CLOSED} SPE 255 FOR 80 GTO 1" in urcap.lines
    urcap.vars["POS"] = 225  # where the fingers stopped, on the cloth
    np.testing.assert_allclose(gripper.opening_m(), 0.085 * 5 / 230)
    assert gripper.open().wait(2.0) is MotionStatus.SUCCEEDED
    assert not gripper.holding()
    assert gripper.opening_m() == 0.085


def test_a_close_on_nothing_reports_nothing_held(urcap: URCap) -> None:
    gripper = _gripper(urcap)
    gripper.activate()
    assert gripper.close().wait(2.0) is MotionStatus.SUCCEEDED
    assert not gripper.holding()  # full stroke: the fingers met each other


def test_a_gripper_fault_fails_the_motion(urcap: URCap) -> None:
    gripper = _gripper(urcap)
    gripper.activate()
    urcap.vars["FLT"] = 0x0E  # overcurrent
    urcap.vars["PRE"] = -1  # ... and the request never echoed
    motion = gripper.close()
    urcap.vars["PRE"] = -1
    assert motion.wait(1.0) is MotionStatus.FAULTED
    assert "fault 0x0e" in motion.message


def test_nothing_listening_is_one_line_naming_the_address() -> None:
    with socket.socket() as probe:  # a loopback port that was free a moment ago
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    device = RobotiqDevice(host="127.0.0.1", port=port, connect_timeout_s=1.0)
    with pytest.raises(HardwareError) as caught:
        RobotiqGripper(device, "right")
    message = str(caught.value)
    assert "\n" not in message
    assert f"the right gripper at 127.0.0.1 on port {port} within 1 s" in message
    assert "URCap" in message
