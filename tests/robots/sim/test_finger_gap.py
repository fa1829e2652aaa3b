"""The simulated finger position: a layer's thickness per sheet held, bunched and noisy."""

from __future__ import annotations

import numpy as np
from unfold_towel.configs.cell import GripperConfig
from unfold_towel.robots.sim.finger_gap import COUNT_M, LAYER_M, gap_reading


def test_one_layer_reads_under_the_default_limit_most_closes_and_two_never() -> None:
    """The default ``one_layer_gap_m`` sits between the two: one layer reads over it now
    and then (cloth bunched in the pads), two layers under it hardly ever (noise)."""
    limit = GripperConfig.model_fields["one_layer_gap_m"].default
    rng = np.random.default_rng(5)
    one = np.array([gap_reading(1, rng) for _ in range(2000)])
    two = np.array([gap_reading(2, rng) for _ in range(2000)])
    assert 0.8 < np.mean(one <= limit) < 0.99
    assert np.mean(two > limit) > 0.99
    assert np.all(one >= LAYER_M - 3 * COUNT_M)
    # Whole counts of the gripper's position register.
    np.testing.assert_allclose(np.round(one / COUNT_M) * COUNT_M, one, atol=1e-12)
    assert gap_reading(0, rng) == 0.0
