"""``relopush plan``: plan one instance, validate it, print its metrics (or JSON), plot it."""

from __future__ import annotations

import argparse
import json

from agents.runner.plan_jobs import BenchJob, certify_failure, plan_job, record
from planners import PLANNER_NAMES
from planners.clock import compile_seconds
from planners.plan import Plan
from scripts.cli import args as a


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush plan``."""
    parser.add_argument("--instances", required=True, type=a.instances,
                        help="instance file, or m2..m8 for the bundled paper files")
    parser.add_argument("--index", type=a.int_range(0), required=True,
                        help="0-based line of the file")
    parser.add_argument("--planner", choices=PLANNER_NAMES, default="relopush")
    parser.add_argument("--plot", type=a.media_path, help="write a Fig.5-style PNG of the plan")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--workspace", type=a.workspace, default=(4.0, 5.2),
                        help="walls WIDTHxHEIGHT in metres")
    parser.add_argument("--time-budget", type=a.positive, default=10.0, help="seconds")
    parser.add_argument("--paper-mode", action="store_true",
                        help="switch off the improvements beyond the paper")


def check(args: argparse.Namespace) -> None:
    """The index must be a line of the file."""
    a.check_index(args.index, args.instances)


def main(args: argparse.Namespace) -> int:
    """Plan, validate, report; exit code 0 on a valid plan, 1 on a failure."""
    inst = args.instances
    job = BenchJob(inst.path, args.index, args.planner, args.workspace, args.time_budget,
                   args.paper_mode)
    scenario, result, problems = plan_job(job)
    cert = None if result.success else certify_failure(job, scenario)
    rec = record(job, result, problems, None if cert is None else cert.failure_class.value)
    rec["instance_file"] = inst.name
    if cert is not None:
        rec["failure_certificate"] = cert.detail
    if isinstance(result, Plan):
        rec["delivery_order"] = list(result.delivery_order)
    rec["validation_problems"] = problems
    rec["kernel_compile_time_s"] = compile_seconds()  # not part of planning_time_s
    if args.json:
        print(json.dumps(rec))
    else:
        for key, value in rec.items():
            print(f"{key:>21}: {value}")
    if args.plot:
        from scripts.cli.plotting import plot_plan

        title = f"{inst.name}[{args.index}] {args.planner}: " + (
            "success" if rec["success"] else str(rec["failure_reason"]))
        plot_plan(scenario, result if isinstance(result, Plan) else None, args.plot, title)
    return 0 if rec["success"] else 1
