"""One depth frame and the grasp pixel in, the towel's features out."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from unfold_towel.frame import DepthFrame
from unfold_towel.geometry import FloatArray
from unfold_towel.perception.anchored import (
    CORNER_REACH_PX,
    anchored_segments,
    bridges,
    interior_ends,
    silhouette_corners,
)
from unfold_towel.perception.assembly import assemble
from unfold_towel.perception.evidence import gather_evidence
from unfold_towel.perception.features import Edge, EdgeKind, Junction, TowelFeatures
from unfold_towel.perception.lines import extract_segments
from unfold_towel.perception.params import PerceptionParams
from unfold_towel.perception.segmentation import (
    BoolImage,
    Segmentation,
    segment_towel,
    validate_frame,
)

DEPTH_WINDOW_PX = 3
NEAR_PERCENTILE = 25.0
"""An edge belongs to the nearer layer at it: its 3D point takes the near side's depth."""


def detect_features(
    frame: DepthFrame,
    grasp_pixel: tuple[float, float],
    grasp_point_camera_m: FloatArray | None = None,
    params: PerceptionParams | None = None,
) -> TowelFeatures:
    """The seed paper's Section II-A on one frame (see ``detect``)."""
    return detect(frame, grasp_pixel, grasp_point_camera_m, params)[0]


def detect(
    frame: DepthFrame,
    grasp_pixel: tuple[float, float],
    grasp_point_camera_m: FloatArray | None = None,
    params: PerceptionParams | None = None,
) -> tuple[TowelFeatures, Segmentation]:
    """The seed paper's Section II-A on one frame, with the towel's segmentation it
    found on the way (what callers that map every towel pixel need too).

    ``grasp_pixel`` is where gripper A holds the towel, from forward kinematics
    through the camera model; ``grasp_point_camera_m`` is that point in 3D when
    known, otherwise it is read off the depth just below the pixel.
    """
    params = params or PerceptionParams()
    validate_frame(frame, grasp_pixel)
    segmentation = segment_towel(frame, grasp_pixel, grasp_point_camera_m, params)
    evidence = gather_evidence(frame.depth_m, segmentation, params)
    segments = extract_segments(evidence, params)
    grasp = np.asarray(grasp_pixel, dtype=np.float64)
    # Borders start at the grasp point, at corners of the silhouette, or at a flap's tip.
    # Under the fingers the cloth crumples: borders from the grasp point must be long.
    shortest = params.min_edge_px
    segments += anchored_segments(evidence, grasp[None], segments, params, 2 * shortest)
    corners = silhouette_corners(segments)
    # Ends of silhouette segments that no corner explains: an edge may start there too.
    ends = [
        p
        for s in segments
        if s.silhouette
        for p in (s.start, s.end)
        if all(np.linalg.norm(p - c) > CORNER_REACH_PX for c in corners)
    ]
    starts = np.array(
        [
            p
            for p in (*corners, *ends)
            if np.linalg.norm(p - grasp) > params.grasp_zone_px  # those are the grasp point
        ]
    ).reshape(-1, 2)
    segments += anchored_segments(evidence, starts, segments, params, shortest)
    tips = np.array(interior_ends(segments, params)).reshape(-1, 2)
    segments += anchored_segments(evidence, tips, segments, params, shortest)
    segments += bridges(evidence, segments, starts, params)
    size = (frame.intrinsics.width_in_pixels, frame.intrinsics.height_in_pixels)
    chains, drafts = assemble(segments, segmentation.down_in_image, grasp, size, params)
    depth, mask = frame.depth_m, segmentation.mask
    edges = []
    for chain in chains:
        pixels = np.array(chain.points)
        depths = np.array([_near_depth(depth, mask, p) for p in pixels])
        edges.append(
            Edge(
                pixels=pixels,
                points_camera_m=frame.intrinsics.deproject(pixels, depths),
                edge_class=chain.edge_class,
                kind=EdgeKind.FOLD if chain.fold else EdgeKind.OUTLINE,
                silhouette=chain.silhouette,
                confidence=float(min(chain.support, 1.0) * min(chain.strength, 1.0)),
                reaches_grasp=chain.reaches_grasp,
            )
        )
    junctions = []
    for draft in drafts:
        z = _near_depth(depth, mask, draft.pixel)
        point = frame.intrinsics.deproject(draft.pixel[None], z)[0]
        junctions.append(
            Junction(
                pixel=(float(draft.pixel[0]), float(draft.pixel[1])),
                point_camera_m=(float(point[0]), float(point[1]), float(point[2])),
                edges=draft.edges,
            )
        )
    g = segmentation.grasp_point_camera_m
    features = TowelFeatures(
        edges=tuple(edges),
        junctions=tuple(junctions),
        grasp_pixel=(float(grasp[0]), float(grasp[1])),
        grasp_point_camera_m=(float(g[0]), float(g[1]), float(g[2])),
        image_size=size,
        towel_pixels=int(mask.sum()),
    )
    return features, segmentation


def _near_depth(depth: npt.NDArray[np.float32], mask: BoolImage, pixel: FloatArray) -> float:
    h, w = depth.shape
    u, v = round(pixel[0]), round(pixel[1])
    for reach in (DEPTH_WINDOW_PX, 3 * DEPTH_WINDOW_PX):
        window = (
            slice(max(v - reach, 0), min(v + reach + 1, h)),
            slice(max(u - reach, 0), min(u + reach + 1, w)),
        )
        values = np.sort(depth[window][mask[window] & (depth[window] > 0)])
        if values.size:
            return float(values[int(NEAR_PERCENTILE / 100.0 * (values.size - 1))])
    return float(np.median(depth[mask]))
