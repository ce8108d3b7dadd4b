"""``relopush bench``: run planners over instance files; JSON lines + a Table I/II summary."""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TextIO

from tqdm import tqdm

from planners import PLANNER_NAMES
from planners.benchmark import (
    BenchJob,
    load_scenarios,
    machine_info,
    parse_workspace,
    resolve_instances,
    run_job,
    summarize,
    warm_up,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush bench``."""
    parser.add_argument("--instances", nargs="+", required=True,
                        help="instance files, or m2..m8 for the bundled paper files")
    parser.add_argument("--planner", nargs="+", choices=PLANNER_NAMES, default=["relopush"])
    parser.add_argument("--limit", type=int, help="first N lines of each file")
    parser.add_argument("--workers", type=int, default=1, help="worker processes")
    parser.add_argument("--out", required=True, help="JSON-lines output file")
    parser.add_argument("--workspace", default="4x5.2", help="walls WIDTHxHEIGHT in metres")
    parser.add_argument("--time-budget", type=float, default=10.0, help="seconds per instance")
    parser.add_argument("--paper-mode", action="store_true",
                        help="switch off the improvements beyond the paper")


def _jobs(args: argparse.Namespace) -> list[BenchJob]:
    ws = parse_workspace(args.workspace)
    jobs = []
    for name in args.instances:
        resolve_instances(name)
        n = len(load_scenarios(name, ws))
        n = n if args.limit is None else min(n, args.limit)
        jobs += [BenchJob(name, k, p, ws, args.time_budget, args.paper_mode)
                 for p in args.planner for k in range(n)]
    return jobs


def _worker_init() -> None:
    warm_up()


def _results(jobs: list[BenchJob], workers: int) -> Iterator[dict[str, Any]]:
    if workers <= 1:
        for job in jobs:
            yield run_job(job)
        return
    with ProcessPoolExecutor(workers, initializer=_worker_init) as pool:
        for fut in as_completed([pool.submit(run_job, j) for j in jobs]):
            yield fut.result()


def _write(out: TextIO, rec: dict[str, Any]) -> None:
    out.write(json.dumps(rec) + "\n")
    out.flush()
    os.fsync(out.fileno())


def _fmt(pair: tuple[float, float], digits: int) -> str:
    return f"{pair[0]:.{digits}f} ({pair[1]:.{digits}f})"


def print_summary(rows: list[dict[str, Any]], header: str) -> None:
    """The Table I/II-style summary: mean (std) over successes, success over all."""
    print(header)
    print(f"{'instances':<16}{'planner':<10}{'n':>4}{'S %':>7}{'infeas':>7}{'S % feas':>9}"
          f"{'T_p ms':>18}{'p95':>7}{'max':>7}{'L_t m':>14}{'L_p m':>14}{'N_pre':>13}"
          f"{'N_obs':>13}")
    for r in rows:
        print(f"{r['instance_file']:<16}{r['planner']:<10}{r['n']:>4}{r['success_pct']:>7.0f}"
              f"{r['n_infeasible']:>7}{r['success_feasible_pct']:>9.1f}"
              f"{_fmt(r['T_p_ms'], 1):>18}{r['T_p_p95_ms']:>7.0f}{r['T_p_max_ms']:>7.0f}"
              f"{_fmt(r['L_t_m'], 1):>14}{_fmt(r['L_p_m'], 1):>14}"
              f"{_fmt(r['N_pre'], 2):>13}{_fmt(r['N_obs'], 2):>13}")


def main(args: argparse.Namespace) -> int:
    """Run every job, writing one fsynced JSON line each, then print the summary."""
    try:
        jobs = _jobs(args)
    except (ValueError, OSError) as e:
        print(f"relopush bench: error: {e}", file=sys.stderr)
        return 2
    info = machine_info()
    print("machine: " + "; ".join(f"{k}={v}" for k, v in info.items()))
    jit = warm_up() if args.workers <= 1 else float("nan")
    print(f"one-off warm-up (numba JIT/caches) in this process: {jit:.2f} s "
          f"(workers warm up in their initializer, untimed)")
    records = []
    with open(args.out, "w", encoding="utf-8") as out:
        for rec in tqdm(_results(jobs, args.workers), total=len(jobs), desc="bench",
                        unit="plan"):
            _write(out, rec)
            records.append(rec)
    key = {(j.instance_file, j.index, j.planner): n for n, j in enumerate(jobs)}
    records.sort(key=lambda r: key[(r["instance_file"], r["index"], r["planner"])])
    header = (f"workspace {args.workspace} m, budget {args.time_budget} s, "
              f"paper_mode={args.paper_mode}, loadavg after: {machine_info()['loadavg']}")
    print_summary(summarize(records), header)
    return 0
