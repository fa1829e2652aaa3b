"""The meshcat preview: the cell, the towel and what the task sees and plans, as it runs.

The scene, all in the base frame (REP-103, z up) unless said otherwise:

- ``robot/<part>``: the cell's URDF meshes, moved with the joint states;
- ``camera``: the camera's optical frame; under it, in that frame, ``cloud`` (the
  latest frame's points), ``edges/<k>`` (detected edges coloured by the side of
  the unfolded towel they are mapped to; grey when unmapped), ``junctions`` and
  ``layers/<k>`` (coloured by the half of the unfolded towel, split by its
  diagonal, that the layer lies in; gold for the diagonal layer);
- ``towel/cloth``: the simulated cloth, where the backend has one (display only);
- ``target/point`` and ``target/approach``: the chosen grasp and the direction the
  fingers come in along; ``target/candidates``: the other candidates;
- ``plan/<arm>/<capsule>``: a ghost of the moving arm (its collision capsules),
  animated along each trajectory before it is sent; ``plan/path``: its TCP path.

The export replaces the ghost's animation with one of the whole run (the robot
from the recorded joint states, in cell time) and writes meshcat's self-contained
HTML, which needs no server and no network to open.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
from meshcat.animation import Animation
from unfold_towel.arms.model import CellModel
from unfold_towel.arms.trajectory import ArmTrajectory
from unfold_towel.arms.visual import CellVisuals, Part
from unfold_towel.configs.cell import ArmName
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray, JointConfiguration, pose_from_xyz_rpy
from unfold_towel.robots.interface import Cell
from unfold_towel.tasks.observe import TaskObserver
from unfold_towel.tasks.outputs import write_all
from unfold_towel.tasks.records import StepRecord
from unfold_towel.topology.analysis import Analysis
from unfold_towel.topology.debug_image import LABEL_BGR

PLAN_FPS = 30
"""Frames per second of a planned trajectory's animation (meshcat's default)."""
RUN_FPS = 10
"""Frames per second of cell time in the exported animation of the whole run."""
LIVE_EVERY_S = 0.1
CLOTH_EVERY_S = 0.5
VIEW_DISTANCE_M = 2.1
VIEW_HEIGHT_M = 0.9
VIEW_TURN_RAD = 0.6
VIEW_DROP_M = 0.3
CLOUD_STRIDE = 2
CLOUD_FAR_M = 4.0
UNMAPPED = 0x9A9A9A
DIAGONAL = 0xE8B820
GHOST = 0x3080FF


def rgb(bgr: tuple[int, int, int]) -> int:
    return (bgr[2] << 16) | (bgr[1] << 8) | bgr[0]


SIDE_COLOUR = {label: rgb(bgr) for label, bgr in LABEL_BGR.items()}


def plan_frames(duration_s: float) -> int:
    """Frames of a trajectory's animation: one per 1/PLAN_FPS s, both ends included."""
    return int(np.ceil(duration_s * PLAN_FPS - 1e-9)) + 1


@dataclass
class Preview(TaskObserver):
    """Draws the run in a meshcat server it starts; ``url`` is where a browser sees it."""

    model: CellModel
    cell: Cell
    visualizer: meshcat.Visualizer = field(init=False)
    history: list[tuple[float, JointConfiguration]] = field(default_factory=list)
    _next_live_s: float = -np.inf
    _next_cloth_s: float = -np.inf

    def __post_init__(self) -> None:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL itself
            self.visualizer = meshcat.Visualizer()
        self.visuals = CellVisuals(self.model)
        self.ghosts: dict[ArmName, tuple[Part, ...]] = {
            arm: self.visuals.capsule_parts(arm) for arm in ("left", "right")
        }
        vis = self.visualizer
        vis["robot"].delete()
        self.visuals.load(vis["robot"])
        camera = self.model.config.camera.pose_in_base.matrix
        vis["camera"].set_transform(camera)
        vis["camera"]["body"].set_object(
            mg.Box([0.12, 0.03, 0.03]), mg.MeshLambertMaterial(color=0x303030)
        )
        material = mg.MeshLambertMaterial(color=GHOST, opacity=0.35, transparent=True)
        for arm, parts in self.ghosts.items():
            for part in parts:
                for child, geometry, offset in part.objects:
                    vis["plan"][arm][part.name][child].set_object(geometry, material)
                    vis["plan"][arm][part.name][child].set_transform(offset)
            vis["plan"][arm].set_property("visible", False)
        self._aim_view()
        self._draw_cloth()

    def _aim_view(self) -> None:
        """meshcat's own camera on the towel, from the depth camera's side and turned
        VIEW_TURN_RAD about the vertical, so the arms and the hang are seen side by side."""
        config = self.model.config
        target = np.asarray(config.hold.tcp_in_base.xyz) - np.array([0.0, 0.0, VIEW_DROP_M])
        towards = np.asarray(config.camera.pose_in_base.xyz) - target
        heading = np.arctan2(towards[1], towards[0]) + VIEW_TURN_RAD
        offset = VIEW_DISTANCE_M * np.array([np.cos(heading), np.sin(heading), 0.0])
        offset[2] = VIEW_HEIGHT_M
        self.visualizer["/Cameras/default"].set_transform(pose_from_xyz_rpy(target, (0, 0, 0)))
        # The camera's own frame is y-up: (x, y, z) in the base is (x, z, -y) there.
        self.visualizer["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
        )

    @property
    def url(self) -> str:
        return str(self.visualizer.url())

    def close(self) -> None:
        """Stop the meshcat server (an exported HTML file stays valid)."""
        process = self.visualizer.window.server_proc
        if process is not None and process.poll() is None:
            process.kill()
            process.wait()

    # --- the task's hooks -------------------------------------------------------------

    def tick(self, q_cell: FloatArray, time_s: float) -> None:
        if time_s < self._next_live_s:
            return
        self._next_live_s = time_s + LIVE_EVERY_S
        self.history.append((time_s, np.array(q_cell)))
        self.show_joints(q_cell)
        if time_s >= self._next_cloth_s:
            self._next_cloth_s = time_s + CLOTH_EVERY_S
            self._draw_cloth()

    def show_joints(self, q_cell: FloatArray) -> None:
        robot = self.visualizer["robot"]
        for name, pose in self.visuals.poses(q_cell).items():
            robot[name].set_transform(pose)

    def captured(self, frame: DepthFrame) -> None:
        vis = self.visualizer
        vis["camera"].set_transform(frame.camera_in_base)
        points = frame.points_camera_m()[::CLOUD_STRIDE, ::CLOUD_STRIDE].reshape(-1, 3)
        depth = points[:, 2]
        keep = (depth > 0) & (depth < CLOUD_FAR_M) & np.isfinite(depth)
        points, depth = points[keep], depth[keep]
        if not len(points):
            vis["camera"]["cloud"].delete()
            return
        shade = (depth - depth.min()) / max(float(np.ptp(depth)), 1e-6)
        colour = np.stack([1.0 - 0.7 * shade, 0.55 + 0.0 * shade, 0.3 + 0.7 * shade])
        vis["camera"]["cloud"].set_object(
            mg.PointsGeometry(points.T.astype(np.float32), colour.astype(np.float32)),
            mg.PointsMaterial(size=0.004),
        )

    def inferred(self, step: StepRecord) -> None:
        vis = self.visualizer
        for name in ("edges", "layers", "junctions"):
            vis["camera"][name].delete()
        vis["target"].delete()
        if step.inference is not None:
            self._draw_analysis(step.inference.result.analysis)
        if step.candidates:
            points = np.array([c.point_in_base for c in step.candidates], dtype=np.float32)
            vis["target"]["candidates"].set_object(
                mg.PointsGeometry(points.T), mg.PointsMaterial(size=0.025, color=0xFFFFFF)
            )

    def planned(self, step: StepRecord) -> None:
        assert step.plan is not None
        grasp = step.plan.waypoint("grasp").pose
        point = np.asarray(grasp.position_in_base, dtype=np.float64)
        approach = np.asarray(grasp.approach_in_base, dtype=np.float64)
        vis = self.visualizer["target"]
        vis["point"].set_object(mg.Sphere(0.015), mg.MeshLambertMaterial(color=0xFF2020))
        vis["point"].set_transform(pose_from_xyz_rpy(point, (0, 0, 0)))
        start = point - 0.15 * approach
        vis["approach"].set_object(
            mg.Line(
                mg.PointsGeometry(np.stack([start, point]).T.astype(np.float32)),
                mg.LineBasicMaterial(color=0xFF2020, linewidth=3),
            )
        )

    def commanding(self, arm: ArmName, trajectory: ArmTrajectory, what: str) -> None:
        """The ghost of ``arm`` played along ``trajectory`` (its other joints where they are
        now), and the TCP's path, before the real arm moves."""
        q_now = self.history[-1][1] if self.history else self.model.home()
        frames = plan_frames(trajectory.duration_s)
        times = np.linspace(0.0, trajectory.duration_s, frames)
        parts = self.ghosts[arm]
        animation = Animation(default_framerate=PLAN_FPS)
        path = []
        for k, t in enumerate(times):
            q = self.model.with_arm(q_now, arm, trajectory.at_time(float(t))[0])
            path.append(self.model.tcp_pose(q, arm)[:3, 3])
            with animation.at_frame(self.visualizer, k) as frame:
                for name, pose in self.visuals.capsule_poses(q, parts).items():
                    frame["plan"][arm][name].set_transform(pose)
        vis = self.visualizer
        for other in self.ghosts:
            vis["plan"][other].set_property("visible", other == arm)
        vis["plan"]["path"].set_object(
            mg.Line(
                mg.PointsGeometry(np.array(path, dtype=np.float32).T),
                mg.LineBasicMaterial(color=GHOST, linewidth=2),
            )
        )
        vis.set_animation(animation, play=True, repetitions=1)

    # --- export -----------------------------------------------------------------------

    def export_html(self, path: Path) -> None:
        write_all({path: self.html()})

    def html(self) -> bytes:
        """The scene as it ends and the whole run as one animation, as one HTML file."""
        vis = self.visualizer
        for arm in self.ghosts:
            vis["plan"][arm].set_property("visible", False)
        if self.history:
            animation = Animation(default_framerate=RUN_FPS)
            start = self.history[0][0]
            for time_s, q in self._resampled(start):
                frame_index = round((time_s - start) * RUN_FPS)
                with animation.at_frame(vis, frame_index) as frame:
                    for name, pose in self.visuals.poses(q).items():
                        frame["robot"][name].set_transform(pose)
            vis.set_animation(animation, play=True, repetitions=1)
        self._draw_cloth()
        return str(vis.static_html()).encode("utf-8")

    def _resampled(self, start: float) -> list[tuple[float, JointConfiguration]]:
        """The history at RUN_FPS of cell time: the last sample at or before each frame."""
        end = self.history[-1][0]
        times = [h[0] for h in self.history]
        out = []
        for k in range(int(np.floor((end - start) * RUN_FPS)) + 1):
            t = start + k / RUN_FPS
            index = max(int(np.searchsorted(times, t, side="right")) - 1, 0)
            out.append((t, self.history[index][1]))
        return out

    # --- drawing ----------------------------------------------------------------------

    def _draw_cloth(self) -> None:
        if self.cell.display_cloth is None:
            return
        vertices, faces = self.cell.display_cloth()
        self.visualizer["towel"]["cloth"].set_object(
            mg.TriangularMeshGeometry(vertices, faces),
            mg.MeshLambertMaterial(color=0xE8E0D0, side=2),
        )

    def _draw_analysis(self, analysis: Analysis) -> None:
        camera = self.visualizer["camera"]
        labels = analysis.edge_labels(analysis.best)
        for index, edge in enumerate(analysis.features.edges):
            points = np.asarray(edge.points_camera_m, dtype=np.float32)
            finite = points[np.all(np.isfinite(points), axis=1)]
            if len(finite) < 2:
                continue
            colour = SIDE_COLOUR.get(labels.get(index, ""), UNMAPPED)
            camera["edges"][str(index)].set_object(
                mg.Line(mg.PointsGeometry(finite.T), mg.LineBasicMaterial(color=colour))
            )
        junctions = np.array([j.point_camera_m for j in analysis.features.junctions], np.float32)
        if len(junctions):
            camera["junctions"].set_object(
                mg.PointsGeometry(junctions.T), mg.PointsMaterial(size=0.02, color=0xFFFFFF)
            )
        best = analysis.best
        width, height = best.size_m
        for k, layer in enumerate(analysis.layers):
            corners = np.asarray(analysis.graph.points_camera_m[list(layer.nodes)], np.float32)
            if len(corners) < 3 or not np.all(np.isfinite(corners)):
                continue
            centre = analysis.layer_polygon_m(best, k).mean(axis=0)
            camera["layers"][str(k)].set_object(
                mg.TriangularMeshGeometry(corners, _fan(len(corners))),
                mg.MeshLambertMaterial(
                    color=_layer_colour(k == analysis.diagonal_layer, centre, width, height),
                    opacity=0.45,
                    transparent=True,
                    side=2,
                ),
            )


def _layer_colour(diagonal: bool, centre: FloatArray, width: float, height: float) -> int:
    """Gold for the diagonal layer; else the colour of the towel side on the layer's half
    of the unfolded towel (the diagonal runs from the held corner at (0, 0) to (w, h))."""
    if diagonal:
        return DIAGONAL
    upper_half = centre[1] * max(width, 1e-6) < centre[0] * max(height, 1e-6)
    return SIDE_COLOUR["upper" if upper_half else "left"]


def _fan(count: int) -> np.ndarray:
    return np.array([[0, k, k + 1] for k in range(1, count - 1)], dtype=np.uint32)
