"""Lattice helpers of the search (unit)."""

from __future__ import annotations

import numpy as np

from planners.search.config import HybridAStarConfig
from planners.search.support import Lattice


def test_chain_samples_are_world_samples_to_the_bit() -> None:
    lat = Lattice.build(HybridAStarConfig())
    rng = np.random.default_rng(3)
    starts = np.column_stack([rng.uniform(0, 4, 50), rng.uniform(0, 5, 50),
                              rng.uniform(-np.pi, np.pi, 50)])
    prims = rng.integers(0, lat.prims.shape[0], 50)
    one_by_one = np.vstack([lat.world_samples(q, int(p)) for q, p in zip(starts, prims,
                                                                         strict=True)])
    np.testing.assert_array_equal(lat.chain_samples(starts, prims), one_by_one)
