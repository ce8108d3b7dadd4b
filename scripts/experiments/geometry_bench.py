"""Benchmark of the planner geometry core (Dubins, collision, Hybrid A*): prints Markdown.

Run ``python -m scripts.experiments.geometry_bench [--instances N] [--repeats R]``. Every figure is
measured here, on this machine, after the numba kernels are loaded; the machine line
(platform, CPU, cores, load average) is printed first because the development machines are
shared and parallel work inflates times. Figures are medians over ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import Counter
from collections.abc import Callable

import numpy as np
from tqdm import tqdm

from agents.runner.provenance import machine_line
from planners.config import PlannerConfig
from planners.geometry import dubins, ompl_adapter
from planners.geometry.collision import CollisionWorld, Footprint
from planners.search.hybrid_astar import HybridAStar, HybridAStarConfig, warm_up
from relopush_gym.geometry import offset_poses
from relopush_gym.specs import BoxSpec, CarSpec, contact_offset
from relopush_gym.tasks.instances import load_instances, resolve_instance_file

Query = tuple[np.ndarray, np.ndarray, CollisionWorld]
_PLANNER = PlannerConfig()
R_PUSH = _PLANNER.r_push
CONTACT = contact_offset(CarSpec(), BoxSpec())  # rear axle -> box centre while pushing [m]
STANDOFF = _PLANNER.standoff  # bumper -> box face at the approach goal [m]


def _median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _random_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack([rng.uniform(0, 4, n), rng.uniform(0, 5.2, n),
                            rng.uniform(-np.pi, np.pi, n)])


def bench_dubins(repeats: int) -> list[str]:
    """Dubins solve / sample throughput, numba vs OMPL's Python binding."""
    rng = np.random.default_rng(0)
    q0, q1 = _random_poses(rng, 10_000), _random_poses(rng, 10_000)
    t_numba = _median_time(lambda: dubins.shortest(q0, q1, R_PUSH), repeats)
    t_ompl = _median_time(lambda: [ompl_adapter.dubins_distance(a, b, R_PUSH)
                                   for a, b in zip(q0[:2000], q1[:2000], strict=True)], repeats)
    batch = dubins.shortest(q0[:2000], q1[:2000], R_PUSH)
    step = 0.05
    t_sample = _median_time(lambda: [dubins.sample(q0[i], batch.word[i], batch.segments[i],
                                                   R_PUSH, step) for i in range(2000)], repeats)
    n_pts = sum(len(dubins.sample(q0[i], batch.word[i], batch.segments[i], R_PUSH, step))
                for i in range(2000))
    return [
        f"| Dubins lengths, numba batch of 10 000 | {t_numba / 1e4 * 1e6:.3f} us/pair |",
        f"| Dubins lengths, OMPL `distance` via the adapter | {t_ompl / 2000 * 1e6:.2f} us/pair |",
        f"| Dubins sampling every 5 cm (`sample` per call, {n_pts / 2000:.0f} pts/curve) "
        f"| {t_sample / 2000 * 1e6:.1f} us/curve |",
    ]


def _graph_edges(scenario_boxes: np.ndarray, goals: np.ndarray) -> tuple[np.ndarray, ...]:
    """Push edges of one PT-graph round: every ordered box pair and box -> own goal, 4 x 4."""
    q0, q1, ign = [], [], []
    n = len(scenario_boxes)
    for i in range(n):
        targets = [(scenario_boxes[j], j) for j in range(n) if j != i] + [(goals[i], -1)]
        for k in range(4):
            src = scenario_boxes[i].copy()
            src[2] += k * np.pi / 2
            start = offset_poses(src, -CONTACT)[0]
            for tgt, j in targets:
                for m in range(4):
                    dst = tgt.copy()
                    dst[2] += m * np.pi / 2
                    q0.append(start)
                    q1.append(offset_poses(dst, -CONTACT)[0])
                    ign.append([i, j])
    return np.array(q0), np.array(q1), np.array(ign)


def bench_edges(repeats: int) -> list[str]:
    """The fused Dubins + sampling + SAT edge kernel on real m3 and m8 graphs."""
    car, box = CarSpec(), BoxSpec()
    fp = Footprint.pushing(car, box)
    rows = []
    for name in ("m3", "m8"):
        sc = load_instances(resolve_instance_file(name))[0]
        world = CollisionWorld(sc.workspace, sc.box_poses(), box.size)
        q0, q1, ign = _graph_edges(sc.box_poses(), sc.goal_poses())
        args = (q0, q1, R_PUSH, 0.05, world, fp, ign)
        t = _median_time(lambda a=args: dubins.edges_free(*a), repeats)  # type: ignore[misc]
        free, _ = dubins.edges_free(*args)
        rows.append(f"| PT-graph round {name} ({len(q0)} edges, {int(free.sum())} free), "
                    f"`edges_free` | {t * 1e3:.2f} ms ({t / len(q0) * 1e6:.2f} us/edge) |")
    rng = np.random.default_rng(1)
    poses = _random_poses(rng, 100_000)
    sc = load_instances(resolve_instance_file("m8"))[0]
    world = CollisionWorld(sc.workspace, sc.box_poses(), box.size)
    t = _median_time(lambda: world.poses_free(poses, fp), repeats)
    rows.append(f"| `poses_free`, pushing footprint vs 8 boxes + walls "
                f"| {t / len(poses) * 1e9:.0f} ns/pose |")
    return rows


def _reach_queries(names: tuple[str, ...], n_inst: int) -> list[Query]:
    """Robot start -> the pre-push pose (0.25 m behind contact) of every face of every box."""
    out = []
    for name in names:
        for sc in load_instances(resolve_instance_file(name))[:n_inst]:
            boxes = sc.box_poses()
            world = CollisionWorld(sc.workspace, boxes, 0.15)
            for i, b in enumerate(boxes):
                for k in range(4):
                    face = b.copy()
                    face[2] += k * np.pi / 2
                    goal = offset_poses(face, -(CONTACT + STANDOFF))[0]
                    out.append((np.asarray(sc.robot, float), goal, world.without([i])))
    return out


def _push_queries(names: tuple[str, ...], n_inst: int) -> list[Query]:
    """MP-style pushes: every push pose of every box -> every arrival pose of its goal."""
    out = []
    for name in names:
        for sc in load_instances(resolve_instance_file(name))[:n_inst]:
            boxes, goals = sc.box_poses(), sc.goal_poses()
            world = CollisionWorld(sc.workspace, boxes, 0.15)
            for i in range(len(boxes)):
                for k in range(4):
                    src = boxes[i].copy()
                    src[2] += k * np.pi / 2
                    for m in range(4):
                        dst = goals[i].copy()
                        dst[2] += m * np.pi / 2
                        out.append((offset_poses(src, -CONTACT)[0],
                                    offset_poses(dst, -CONTACT)[0], world.without([i])))
    return out


def bench_hybrid_astar(label: str, planner: HybridAStar, fp: Footprint,
                       queries: list[Query]) -> list[str]:
    """Status counts and time / expansion statistics of a batch of queries."""
    stats = []
    for start, goal, world in tqdm(queries, desc=label, file=sys.stderr, leave=False):
        r = planner.plan(start, goal, world, fp)
        stats.append((r.status.name, r.expansions, r.time_s))
    rows = []
    for status, count in sorted(Counter(s for s, _, _ in stats).items()):
        t = np.array([x[2] for x in stats if x[0] == status]) * 1e3
        e = np.array([x[1] for x in stats if x[0] == status])
        rows.append(f"| {label} | {status} | {count} | {np.median(t):.2f} | {t.mean():.2f} "
                    f"| {np.percentile(t, 90):.2f} | {t.max():.2f} | {e.mean():.0f} "
                    f"| {e.max()} |")
    total = sum(x[2] for x in stats)
    n_exp = sum(x[1] for x in stats)
    rows.append(f"| {label} | all | {len(stats)} | | total {total:.2f} s | | "
                f"| {total / max(n_exp, 1) * 1e6:.1f} us/expansion (incl. per-query setup) | |")
    return rows


def main(argv: list[str] | None = None) -> int:
    """Print the machine and every measurement as Markdown tables."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--instances", type=int, default=10, help="instances per scenario")
    parser.add_argument("--repeats", type=int, default=5, help="repeats of the micro benchmarks")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    warm_up()
    print(f"numba kernels loaded in {time.perf_counter() - t0:.2f} s\n")
    print(f"Machine: {machine_line()}\n")
    print("| quantity | median |\n|---|---|")
    for row in bench_dubins(args.repeats) + bench_edges(args.repeats):
        print(row)
    car, box = CarSpec(), BoxSpec()
    reach = HybridAStar(HybridAStarConfig())
    push = HybridAStar(HybridAStarConfig(turning_radius=R_PUSH, allow_reverse=False))
    names = ("m3", "m5", "m8")
    print("\n| queries | status | n | median ms | mean ms | p90 ms | max ms | mean exp "
          "| max exp |\n|---|---|---|---|---|---|---|---|---|")
    for row in bench_hybrid_astar("reach (car, reverse)", reach, Footprint.car(car),
                                  _reach_queries(names, args.instances)):
        print(row)
    for row in bench_hybrid_astar("push (car+box, forward)", push, Footprint.pushing(car, box),
                                  _push_queries(names, max(1, args.instances // 5))):
        print(row)
    print(f"\nMachine at the end: {machine_line()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
