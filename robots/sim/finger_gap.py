"""The simulated gripper's finger position: how far apart its fingers stopped when they
closed on cloth, as a Robotiq 2F-85 reports it (its POS register).

Closed on cloth, the fingers stop at the cloth's squeezed thickness, so the gap
tells how many layers they hold (:func:`layers_held`), each LAYER_M thick. Cloth
gathered unevenly between the pads reads thicker than its layers: a draw per
close of BUNCH_LAYERS (a half-normal's scale, in layers), on top of the sensor's
noise and its count's step. What this flatters: a corner doubled over on itself
within the pinch reads as one layer here, where a real gripper reads two.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from unfold_towel.configs.cell import ROBOTIQ_STROKE_M, ROBOTIQ_TOUCHING_COUNT
from unfold_towel.robots.sim.cloth import ClothWorld

LAYER_M = 0.002
"""A terry layer squeezed between the pads at a 2F-85's force: about half its free
thickness of 4-5 mm."""
BUNCH_LAYERS = 0.4
"""Scale of the half-normal extra thickness, in layers: one layer reads over 1.75 layers
about one close in fifteen."""
NOISE_M = 0.0002
COUNT_M = ROBOTIQ_STROKE_M / ROBOTIQ_TOUCHING_COUNT
"""The 2F-85's stroke over its counts from open to fingertips touching, as a real
cell's driver converts them (``RobotiqGripper.opening_m``)."""


def layers_held(cloth: ClothWorld, pinched: npt.ArrayLike) -> int:
    """Layers of cloth between the pads: one per sheet caught (``ClothWorld.sheets``: a
    corner, a layer lying behind it), two for a sheet folded in. All caught vertices lie
    within the pinch radius of the TCP, so a flat sheet's lie within twice that of each
    other on the unfolded towel too; a sheet whose caught vertices lie farther apart
    there goes out of the pinch and back in (a fold pinched in with its corner, in one
    piece with it on the grid)."""
    diameter = 2.0 * cloth.pinch_radius_m * 1.02  # the edges stretch a little
    layers = 0
    for sheet in cloth.sheets(pinched):
        uv = cloth.grid_uv[sheet]
        spread = np.linalg.norm(uv[:, None, :] - uv[None, :, :], axis=2).max()
        layers += 2 if spread > diameter else 1
    return layers


def gap_reading(layers: int, rng: np.random.Generator) -> float:
    """The gap (m) reported by fingers closed on ``layers`` layers of cloth (0: nothing)."""
    if layers <= 0:
        return 0.0
    thickness = LAYER_M * (layers + abs(rng.normal(0.0, BUNCH_LAYERS)))
    noisy = thickness + rng.normal(0.0, NOISE_M)
    return float(max(round(noisy / COUNT_M), 0) * COUNT_M)
