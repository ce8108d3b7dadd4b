"""``relopush env-bench``: env control steps/s and render frames/s, with reference envs.

Prints the machine (platform, CPU, cores, load average), then for every registered id the
median control steps/s (single process, no rendering) and, in the same run, CartPole-v1 and
(with ``--pusht-python``) gym-pusht's PushT-v0 from a separate venv (its pins clash with
ours), e.g.::

    python3 -m venv PUSHT_VENV && PUSHT_VENV/bin/pip install gym-pusht
    relopush env-bench --pusht-python PUSHT_VENV/bin/python
"""

from __future__ import annotations

import argparse
import functools
import os
import statistics
import time
from collections.abc import Callable
from dataclasses import asdict

from agents.runner.provenance import machine, machine_line
from relopush_gym.files import write_json
from scripts.cli import args as a
from scripts.cli.env_throughput import (
    env_ids,
    interleaved,
    pusht_rate,
    render_rate,
    step_rate,
)
from scripts.cli.progress import Progress

PUSHT = "PushT-v0 (gym-pusht, state) steps/s"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's options."""
    parser.add_argument("--steps", type=a.int_range(5), default=3000,
                        help="control steps per repeat (>= 5)")
    parser.add_argument("--frames", type=a.count, default=300,
                        help="rendered frames per repeat")
    parser.add_argument("--repeats", type=a.count, default=5,
                        help="round-robin rounds over all cases; the median is kept")
    parser.add_argument("--ids", nargs="*", type=a.env_id, default=None,
                        help="env ids (default: all)")
    parser.add_argument("--pusht-python", default=None,
                        help="interpreter of a venv with gym-pusht (it needs pymunk<7)")
    parser.add_argument("--json", type=a.media_path, default=None,
                        help="also write the figures to this file")
    parser.add_argument("--cpu-time", action="store_true",
                        help="time env steps by this process's CPU time (robust to load)")


def check(args: argparse.Namespace) -> None:
    """``--pusht-python`` must be an executable file."""
    p = args.pusht_python
    if p is not None and not (os.path.isfile(p) and os.access(p, os.X_OK)):
        raise a.UsageError(f"--pusht-python {p!r} is not an executable file")


def _measurements(args: argparse.Namespace) -> list[tuple[str, Callable[[], float]]]:
    ids = args.ids or env_ids()
    clock = time.process_time if args.cpu_time else time.perf_counter
    rate = functools.partial(step_rate, clock=clock)
    jobs: list[tuple[str, Callable[[], float]]] = [
        (f"{i} steps/s", functools.partial(rate, i, args.steps)) for i in ids]
    jobs += [("ReloPush-m8-v0 obs_mode=goal steps/s",
              lambda: rate("ReloPush-m8-v0", args.steps, obs_mode="goal")),
             ("ReloPush-m8-v0 obs_mode=ego steps/s",
              lambda: rate("ReloPush-m8-v0", args.steps, obs_mode="ego")),
             ("ReloPush-m8-v0 obs_mode=pixels steps/s",
              lambda: rate("ReloPush-m8-v0", args.steps // 5, obs_mode="pixels")),
             ("ReloPush-m3-v0 render frames/s", lambda: render_rate("ReloPush-m3-v0", args.frames)),
             ("ReloPush-m8-v0 render frames/s", lambda: render_rate("ReloPush-m8-v0", args.frames)),
             ("CartPole-v1 steps/s", lambda: rate("CartPole-v1", args.steps * 10))]
    if args.pusht_python:
        jobs.append((PUSHT,
                     lambda: pusht_rate(args.pusht_python, args.steps)))
    return jobs


def main(args: argparse.Namespace) -> int:
    """Run the benchmark and print a table (and optionally JSON)."""
    before = machine()
    print(f"machine: {machine_line(before)}")
    cases = _measurements(args)
    with Progress(len(cases) * args.repeats, "env-bench", "run") as bar:
        rates = interleaved(cases, args.repeats, progress=lambda _: bar.update())
    width = max(len(r.name) for r in rates)
    for r in rates:
        runs = ", ".join(f"{v:.0f}" for v in r.runs)
        print(f"{r.name:<{width}}  {r.median:>9.0f}   (runs: {runs})")
    by_name = {r.name: r for r in rates}
    m8, pusht = by_name.get("ReloPush-m8-v0 steps/s"), by_name.get(PUSHT)
    if m8 and pusht:
        per_round = sorted(a / b for a, b in zip(m8.runs, pusht.runs, strict=True))
        print(f"ReloPush-m8-v0 / PushT-v0: {m8.median / pusht.median:.2f}x of the medians, "
              f"per-round median {statistics.median(per_round):.2f}x "
              f"(range {per_round[0]:.2f}-{per_round[-1]:.2f}; floor 1x, aim 2x)")
    print(f"machine after: {machine_line()}")
    if args.json:
        write_json(args.json, {"machine": before,
                               "rates": [asdict(r) for r in rates]}, indent=2)
    return 0
