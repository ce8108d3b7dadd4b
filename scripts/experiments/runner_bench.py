"""Scaling of the experiment runner from 1 to N workers (a benchmark script that prints).

Example::

    python -m scripts.experiments.runner_bench --instances m5 --limit 30 --workers 1 2 --repeats 2

Runs the same ``plan`` jobs with each worker count (and backend), rounds interleaved so
that load changes hit every case alike; prints the wall time of each run, the median per
case, the speed-up and the scaling efficiency ``T_1 / (n * T_n)`` against the 1-worker
process run, and the machine's load before and after. Wall times include each worker's
untimed-in-records numba warm-up (from the on-disk cache) and, for Ray, its start. The CPU
time the jobs got shows how many cores the run actually had on a shared machine.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from agents.runner import Job, run_jobs
from agents.runner.builtin import plan_jobs
from agents.runner.provenance import machine_line
from scripts.cli import args as a


def _parser() -> argparse.ArgumentParser:
    p = a.OneLineParser(prog="python -m scripts.experiments.runner_bench", description=__doc__)
    p.add_argument("--instances", type=a.instances, default="m5")
    p.add_argument("--limit", type=a.count, default=30)
    p.add_argument("--workers", type=a.count, nargs="+", default=[1, 2])
    p.add_argument("--backends", nargs="+", choices=["process", "ray"], default=["process"])
    p.add_argument("--repeats", type=a.count, default=2)
    p.add_argument("--sleep", type=a.positive, default=None,
                   help="time the runner alone: echo jobs that sleep this long [s] instead "
                        "of plans (no CPU needed, so a busy machine does not mask it)")
    return p


def _time(backend: str, workers: int, args: argparse.Namespace, folder: Path
          ) -> tuple[float, float]:
    """Wall time of one run [s] and the CPU time its jobs got [s]."""
    jobs = plan_jobs([args.instances], ["relopush"], args.limit, (4.0, 5.2), 10.0, False)
    if args.sleep is not None:
        jobs = [Job("echo", {"sleep_s": args.sleep}, k) for k in range(args.limit)]
    t0 = time.perf_counter()
    s = run_jobs(jobs, folder / f"{backend}{workers}.jsonl", backend, workers, force=True)
    if not s.complete:
        raise RuntimeError("incomplete run")
    return time.perf_counter() - t0, sum(r["job_cpu_time_s"] for r in s.records)


def main(argv: list[str] | None = None) -> int:
    """Measure and print."""
    args = _parser().parse_args(argv)
    cases = [(b, w) for b in args.backends for w in args.workers]
    print(f"machine before: {machine_line()}")
    times: dict[tuple[str, int], list[float]] = {c: [] for c in cases}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            for backend, workers in cases:
                t, cpu = _time(backend, workers, args, Path(tmp))
                times[(backend, workers)].append(t)
                print(f"round {r + 1}: {backend:<8} workers={workers}: {t:6.1f} s wall, jobs "
                      f"got {cpu:5.1f} CPU-s ({cpu / t:4.2f} cores on average)", flush=True)
    base = statistics.median(times.get(("process", 1)) or times[cases[0]])
    what = (f"{args.limit} echo jobs sleeping {args.sleep} s" if args.sleep is not None
            else f"{args.limit} ReloPush plans of {args.instances.name}")
    print(f"{what}; median of {args.repeats}")
    for (backend, workers), ts in times.items():
        med = statistics.median(ts)
        print(f"{backend:<8} workers={workers}: {med:6.1f} s  speed-up {base / med:4.2f}x  "
              f"efficiency {base / (workers * med):5.0%}")
    print(f"machine after: {machine_line()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
