from __future__ import annotations

import re

from planners.geometry.collision import Footprint
from planners.search.hybrid_astar import HybridAStar, HybridAStarConfig
from relopush_gym.specs import CarSpec
from scripts.experiments import geometry_bench as G


def test_micro_benchmarks_report_positive_figures() -> None:
    rows = G.bench_dubins(1) + G.bench_edges(1)
    assert len(rows) == 6
    for row in rows:
        value = re.search(r"\| ([0-9.]+) (us|ms|ns)", row)
        assert value is not None and float(value.group(1)) > 0.0, row
    assert "1024 edges" in rows[4]  # m8: 8 boxes x 7 others + own goal, 4 x 4 poses


def test_hybrid_astar_batch_table() -> None:
    queries = G._reach_queries(("m3",), 1)[:6]
    rows = G.bench_hybrid_astar("reach", HybridAStar(HybridAStarConfig()),
                                Footprint.car(CarSpec()), queries)
    counts = [int(r.split("|")[3]) for r in rows[:-1]]
    assert sum(counts) == 6
    assert rows[-1].startswith("| reach | all | 6 |")
