"""``relopush bench``: run planners over instance files on the runner; a Table I/II summary.

Each job plans one instance line with one planner and validates the plan (an invalid plan
counts as a failure). Records stream to ``--out`` as JSON lines (``agents.runner``); the
summary gives S % over all instances and over those not provably infeasible (each failure
carries a certificate, ``planners.certificate``), mean (std), median, p95 and max over
successes, and failures by reason.
"""

from __future__ import annotations

import argparse
from collections import Counter
from typing import Any

from agents.runner import run_jobs
from agents.runner.builtin import plan_jobs
from agents.runner.provenance import machine_line
from agents.runner.summary import Group, summarize
from planners import PLANNER_NAMES
from scripts.cli import args as a
from scripts.cli.progress import Progress

#: Table I/II columns: name -> (record field, scale), digits.
METRICS = {"T_p ms": ("planning_time_s", 1e3), "L_t m": ("total_length_m", 1.0),
           "L_p m": ("push_length_m", 1.0), "N_pre": ("n_prerelocations", 1.0),
           "N_obs": ("n_blocker_removals", 1.0)}
DIGITS = {"T_p ms": 1, "L_t m": 1, "L_p m": 1, "N_pre": 2, "N_obs": 2}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush bench``."""
    parser.add_argument("--instances", nargs="+", required=True, type=a.instances,
                        help="instance files, or m2..m8 for the bundled paper files")
    parser.add_argument("--planner", nargs="+", choices=PLANNER_NAMES, default=["relopush"])
    parser.add_argument("--limit", type=a.count, help="first N lines of each file")
    parser.add_argument("--workspace", type=a.workspace, default=(4.0, 5.2),
                        help="walls WIDTHxHEIGHT in metres (default 4x5.2)")
    parser.add_argument("--time-budget", type=a.positive, default=10.0,
                        help="seconds per instance")
    parser.add_argument("--paper-mode", action="store_true",
                        help="switch off the improvements beyond the paper")
    a.add_run_arguments(parser)


def check(args: argparse.Namespace) -> None:
    """Output and worker checks (everything else is checked as it is parsed)."""
    a.check_run_arguments(args)


def bench_groups(records: list[dict[str, Any]]) -> list[Group]:
    """Per (instance file, planner) summaries of bench records."""
    return summarize(records, ("instance_file", "planner"), METRICS)


def infeasible_counts(records: list[dict[str, Any]]) -> Counter[tuple[str, ...]]:
    """Provably infeasible failures per (instance file, planner)."""
    return Counter((r["instance_file"], r["planner"]) for r in records
                   if r.get("failure_class") == "provably_infeasible")


def format_groups(groups: list[Group], infeasible: Counter[tuple[str, ...]]) -> list[str]:
    """The plain-text table: S % (all, and not provably infeasible), T_p, lengths, counts.

    T_p is mean (std) / median / p95 / max over successes; failures are counted by reason.
    """
    lines = [f"{'instances':<12}{'planner':<10}{'n':>4}{'S %':>6}{'infeas':>7}{'S % feas':>9}"
             f"{'T_p ms':>16}{'med':>8}{'p95':>8}{'max':>8}{'L_t m':>13}{'L_p m':>13}"
             f"{'N_pre':>13}{'N_obs':>13}  failures"]
    for g in groups:
        t = g.stats["T_p ms"]
        bad = infeasible[g.key]
        feas = f"{100.0 * g.n_success / (g.n - bad):.1f}" if g.n > bad else "-"
        cells = "".join(f"{g.stats[k].cell(DIGITS[k]):>13}" for k in list(METRICS)[1:])
        lines.append(f"{g.key[0]:<12}{g.key[1]:<10}{g.n:>4}{g.success_pct:>6.0f}{bad:>7}"
                     f"{feas:>9}{t.cell(1):>16}{t.value('median', 0):>8}"
                     f"{t.value('p95', 0):>8}{t.value('max', 0):>8}{cells}  "
                     f"{g.failures_text()}")
    return lines


def main(args: argparse.Namespace) -> int:
    """Run every job on the runner, then print the summary."""
    ws = args.workspace
    jobs = plan_jobs(args.instances, args.planner, args.limit, ws, args.time_budget,
                     args.paper_mode)
    print(f"machine: {machine_line()}")
    print(f"{len(jobs)} plans on the {args.backend} backend, {args.workers} worker(s); numba "
          f"warm-up once per worker, untimed")
    with Progress(len(jobs), "bench", "plan") as bar:
        summary = run_jobs(jobs, args.out, args.backend, args.workers, args.resume,
                           args.force, on_record=bar.update)
    print(f"workspace {ws[0]:g}x{ws[1]:g} m, budget {args.time_budget} s, "
          f"paper_mode={args.paper_mode}; {summary.n_ran} run, {summary.n_resumed} resumed, "
          f"{summary.wall_time_s:.1f} s wall")
    records = summary.records
    print("\n".join(format_groups(bench_groups(records), infeasible_counts(records))))
    print(f"machine after: {machine_line()}")
    print(f"wrote {len(summary.records)} records to {summary.out}")
    return 0
