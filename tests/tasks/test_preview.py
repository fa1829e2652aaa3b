"""The meshcat preview: a dry run moves nothing and writes its pictures; the live scene
holds what the issue lists; the exported HTML draws the cell in a real browser."""

from __future__ import annotations

import asyncio
import base64
import json
import os
import shutil
import subprocess
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt
import pytest
import umsgpack
from tornado.websocket import websocket_connect
from unfold_towel.arms.grasp_plan import GraspPlanner
from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.configs.cell import ArmName, CellConfig, SimConfig, TaskConfig
from unfold_towel.robots.dry import dry_cell
from unfold_towel.robots.sim.backend import SimArm, SimGripper, SimWorld, sim_cell
from unfold_towel.tasks.cli import main
from unfold_towel.tasks.observe import TaskObserver
from unfold_towel.tasks.preview import Preview, plan_frames
from unfold_towel.tasks.states import State
from unfold_towel.tasks.unfold import UnfoldTask

from tests.conftest import ROBOT_YAML

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@dataclass
class DryRun:
    code: int
    reached: list[str]
    report: Path
    html: Path


@pytest.fixture(scope="module")
def dry_run(tmp_path_factory: pytest.TempPathFactory) -> DryRun:
    """``unfold-towel --config configs/robot.yaml --dry-run`` with every command the sim
    backend could receive recorded instead of obeyed."""
    folder = tmp_path_factory.mktemp("dry")
    reached: list[str] = []
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(SimArm, "execute", lambda self, t: reached.append(f"{self.name} execute"))
        patch.setattr(SimArm, "stop", lambda self: reached.append(f"{self.name} stop"))
        patch.setattr(SimGripper, "close", lambda self: reached.append(f"{self.name} close"))
        patch.setattr(SimGripper, "open", lambda self: reached.append(f"{self.name} open"))
        args = ["--config", str(ROBOT_YAML), "--dry-run", "--report", str(folder / "report")]
        code = main([*args, "--preview-html", str(folder / "preview.html")])
    return DryRun(code, reached, folder / "report", folder / "preview.html")


def test_a_dry_run_on_the_default_cell_reaches_no_device_and_writes_html_and_figures(
    dry_run: DryRun,
) -> None:
    assert dry_run.code == 0
    assert dry_run.reached == []
    step = dry_run.report / "step_01"
    for name in ("perception.png", "layers.png", "layout.png", "topology.png", "plan.json"):
        picture = step / name
        assert picture.stat().st_size > 1000, name
    layout = cv2.imread(str(step / "layout.png"))
    assert layout is not None
    assert layout.shape[1] == 2 * layout.shape[0]  # the winner beside the runner-up
    html = dry_run.html.read_text()
    assert "<!DOCTYPE html>" in html[:500]
    assert (dry_run.report / "preview.html").read_text() == html
    for reference in ('src="http', "src='http", 'href="http'):  # nothing to fetch: offline
        assert reference not in html


def test_a_dry_run_on_a_recorded_frame_plans_from_the_file(dry_run: DryRun, tmp_path: Path) -> None:
    frame = dry_run.report / "step_01" / "depth.png"
    html = tmp_path / "frame.html"
    code = main(
        [
            "--config",
            str(ROBOT_YAML),
            "--dry-run",
            "--frame",
            str(frame),
            "--preview-html",
            str(html),
        ]
    )
    assert code == 0
    assert html.stat().st_size > 1_000_000


def test_a_dry_run_on_the_real_cell_config_opens_no_device(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """With the live preview on: its URL is printed before the run."""
    from unfold_towel.robots import real

    def no_device(*args: object, **kwargs: object) -> None:
        raise AssertionError("a dry run opened a real device")

    monkeypatch.setattr(real, "open_real_cell", no_device)
    monkeypatch.setattr(real, "open_camera", no_device)
    real_cell = ROBOT_YAML.parent / "real_cell.yaml"
    args = ["--config", str(real_cell), "--dry-run", "--preview", "--report", str(tmp_path / "r")]
    assert main(args) == 0
    assert (tmp_path / "r" / "step_01" / "layout.png").is_file()
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("unfold-towel: meshcat preview at http://127.0.0.1:")
    assert out[-1].startswith("unfold-towel: dry run planned after 1 steps")


def test_a_frame_without_dry_run_is_refused_before_anything_opens(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["--config", str(ROBOT_YAML), "--frame", str(tmp_path / "x.png")]) == 2
    assert "--frame: a recorded frame can only be dry-run" in capsys.readouterr().err


# --- the live preview ---------------------------------------------------------------


@dataclass
class Commands(TaskObserver):
    sent: list[tuple[ArmName, ArmTrajectory]] = field(default_factory=list)

    def commanding(self, arm: ArmName, trajectory: ArmTrajectory, what: str) -> None:
        self.sent.append((arm, trajectory))


async def _scene(url: str) -> list[dict[str, Any]]:
    """Everything the server sends a newly connected browser."""
    connection = await websocket_connect(url)
    messages = []
    while True:
        try:
            message = await asyncio.wait_for(connection.read_message(), timeout=3.0)
        except TimeoutError:
            break
        if message is None:
            break
        assert isinstance(message, bytes)
        messages.append(umsgpack.unpackb(message))
    connection.close()
    return messages


def test_the_live_preview_serves_the_scene_and_animates_the_planned_trajectory(
    config: CellConfig, planner: GraspPlanner
) -> None:
    small = config.model_copy(
        update={
            "sim": SimConfig(towel_size_m=(0.5, 0.4), towel_spacing_m=0.05),
            "task": TaskConfig(settle_s=1.0),
        }
    )
    _, q = planner.holding_configuration()
    world = SimWorld(small, planner.cell, q, seed=7)
    cell = dry_cell(sim_cell(world), planner.cell, small.safety)
    preview = Preview(planner.cell, cell)
    commands = Commands()
    try:
        task = UnfoldTask(small, planner.cell, planner, cell, 0, [preview, commands], dry_run=True)
        outcome = task.run()
        assert outcome.state is State.PLANNED
        url = preview.url.replace("http://", "ws://").removesuffix("static/")
        messages = asyncio.run(_scene(url))
    finally:
        preview.close()
    objects = {m["path"] for m in messages if m["type"] == "set_object"}
    for prefix in (
        "/meshcat/robot/right_forearm_link_0/mesh",
        "/meshcat/robot/left_gripper_body_0/mesh",
        "/meshcat/towel/cloth",
        "/meshcat/camera/cloud",
        "/meshcat/camera/edges/",
        "/meshcat/camera/layers/",
        "/meshcat/target/point",
        "/meshcat/target/approach",
        "/meshcat/plan/path",
        "/meshcat/plan/right/",
    ):
        assert any(p.startswith(prefix) for p in objects), f"no {prefix} in the scene"
    moved = {m["path"] for m in messages if m["type"] == "set_transform"}
    assert "/meshcat/robot/right_forearm_link_0" in moved
    animations = [m for m in messages if m["type"] == "set_animation"]
    assert len(animations) == 1
    arm, last = commands.sent[-1]
    tracks = [
        track
        for clip in animations[0]["animations"]
        if clip["path"].startswith(f"/meshcat/plan/{arm}/")
        for track in clip["clip"]["tracks"]
    ]
    assert tracks
    frames = plan_frames(last.duration_s)
    assert frames > 10
    assert {len(track["keys"]) for track in tracks} == {frames}


# --- the exported HTML in a real browser --------------------------------------------


class Browser:
    """Headless Chromium with one page, driven over its DevTools protocol: real time, not
    --virtual-time-budget, which now and then never expires on a WebGL page."""

    def __init__(self, profile: Path) -> None:
        self.process = subprocess.Popen(
            [
                str(CHROMIUM),
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--enable-unsafe-swiftshader",
                "--use-angle=swiftshader",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                f"--user-data-dir={profile}",
                "--window-size=1000,750",
                "--remote-debugging-port=0",
                "about:blank",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env={**os.environ, "HOME": str(profile)},
        )
        self.profile = profile
        self.ids = iter(range(1, 1_000_000))

    async def open(self, url: str) -> None:
        active = self.profile / "DevToolsActivePort"
        for _ in range(300):
            if active.is_file() and active.read_text().strip():
                break
            await asyncio.sleep(0.1)
        port = int(active.read_text().split()[0])
        for _ in range(100):
            try:
                pages = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json").read())
                break
            except OSError:
                await asyncio.sleep(0.1)
        page = next(p for p in pages if p["type"] == "page")
        self.socket = await websocket_connect(
            page["webSocketDebuggerUrl"], max_message_size=1 << 28
        )
        await self.call("Page.navigate", url=url)

    async def call(self, method: str, **params: Any) -> dict[str, Any]:
        ident = next(self.ids)
        await self.socket.write_message(
            json.dumps({"id": ident, "method": method, "params": params})
        )
        while True:
            message = await asyncio.wait_for(self.socket.read_message(), timeout=60)
            assert isinstance(message, str), "the browser closed its DevTools connection"
            reply = json.loads(message)
            if reply.get("id") == ident:
                assert "error" not in reply, reply
                return dict(reply["result"])

    async def still(self, out: Path, within_s: float = 90.0) -> npt.NDArray[np.uint8]:
        """A screenshot once two in a row, a second apart, are the same (loaded, the
        animation over)."""
        previous = None
        for _ in range(int(within_s)):
            await asyncio.sleep(1.0)
            shot = await self.call("Page.captureScreenshot", format="png")
            decoded = cv2.imdecode(np.frombuffer(base64.b64decode(shot["data"]), np.uint8), 1)
            assert decoded is not None, "the browser sent no PNG"
            picture = np.asarray(decoded, dtype=np.uint8)
            if previous is not None and np.array_equal(picture, previous):
                cv2.imwrite(str(out), picture)
                return picture
            previous = picture
        raise AssertionError(f"the page did not come to rest within {within_s:g} s")

    async def hide(self, path: str) -> None:
        command = {"type": "set_property", "path": path, "property": "visible", "value": False}
        await self.call(
            "Runtime.evaluate", expression=f"viewer.handle_command({json.dumps(command)})"
        )

    def close(self) -> None:
        self.process.kill()
        self.process.wait()


def _changed(a: npt.NDArray[np.uint8], b: npt.NDArray[np.uint8]) -> float:
    return float(np.mean(np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > 40))


@pytest.mark.skipif(
    CHROMIUM is None, reason="no chromium: `apt-get install chromium` (.ci/run installs it)"
)
def test_the_exported_html_draws_the_scene_with_the_robot_in_view(
    dry_run: DryRun, tmp_path: Path
) -> None:
    """The exported file opened from disk; screenshots of it as it is, with the robot
    hidden, and with everything hidden."""

    async def look() -> list[npt.NDArray[np.uint8]]:
        browser = Browser(tmp_path / "profile")
        try:
            await browser.open(dry_run.html.as_uri())
            shown = await browser.still(tmp_path / "shown.png")
            await browser.hide("/meshcat/robot")
            without_robot = await browser.still(tmp_path / "no_robot.png")
            await browser.hide("/meshcat")
            return [shown, without_robot, await browser.still(tmp_path / "empty.png")]
        finally:
            browser.close()

    shown, without_robot, empty = asyncio.run(look())
    assert _changed(shown, empty) > 0.05, "the scene is not drawn"
    assert _changed(shown, without_robot) > 0.01, "the robot is not in view"
    assert _changed(without_robot, empty) > 0.01, "nothing but the robot is drawn"
