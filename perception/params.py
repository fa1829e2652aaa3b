"""Tuning of the feature detector, in one value so that a cell can override it."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PerceptionParams:
    class_tolerance_deg: float = 20.0
    """An edge within this of the image's vertical (or horizontal) is of that class."""
    max_reach_m: float = 1.4
    """No towel point lies farther than this from the grasp point (a 0.9 x 1.1 m towel)."""
    gripper_clearance_m: float = 0.012
    """Points less than this below the grasp point belong to the gripper's fingers."""
    surface_jump_m: float = 0.12
    """A depth step larger than this between neighbours separates two objects."""
    min_towel_pixels: int = 300
    inner_scale_px: float = 1.5
    """Smoothing of the depth before looking for layer steps."""
    step_snr: float = 6.0
    """How far above the noise a layer step's mean strength along its line must be."""
    min_step_mm_per_px: float = 0.25
    """The weakest step strength accepted, whatever the noise (about a 1.5 mm step)."""
    min_edge_px: float = 14.0
    max_gap_px: float = 9.0
    """Evidence gaps bridged while following one edge."""
    merge_gap_px: float = 50.0
    """Same-class edges whose ends are this close and collinear are one edge (Sec. II-A)."""
    merge_angle_deg: float = 10.0
    junction_radius_px: float = 8.0
    grasp_zone_px: float = 16.0
    """Edges meeting this close to the grasp pixel (4 cm at 1.5 m) meet at the grasp point,
    inside the fingers: no junction of their own."""
    extend_to_grasp_px: float = 18.0
    """A vertical edge pointing within this of the grasp pixel is extended to it."""
    douglas_peucker_px: float = 2.0
