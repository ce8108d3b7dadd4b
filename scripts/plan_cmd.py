"""``relopush plan``: plan one instance, validate it, print its metrics (or JSON), plot it."""

from __future__ import annotations

import argparse
import json
import sys

from planners import PLANNER_NAMES
from planners.benchmark import (
    BenchJob,
    certify_failure,
    parse_workspace,
    plan_job,
    record,
    resolve_instances,
)
from planners.plan import Plan


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush plan``."""
    parser.add_argument("--instances", required=True,
                        help="instance file, or m2..m8 for the bundled paper files")
    parser.add_argument("--index", type=int, required=True, help="0-based line of the file")
    parser.add_argument("--planner", choices=PLANNER_NAMES, default="relopush")
    parser.add_argument("--plot", help="write a Fig.5-style PNG of the plan here")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--workspace", default="4x5.2", help="walls WIDTHxHEIGHT in metres")
    parser.add_argument("--time-budget", type=float, default=10.0, help="seconds")
    parser.add_argument("--paper-mode", action="store_true",
                        help="switch off the improvements beyond the paper")


def main(args: argparse.Namespace) -> int:
    """Plan, validate, report; exit code 0 on a valid plan, 1 on a failure, 2 on bad input."""
    try:
        resolve_instances(args.instances)
        job = BenchJob(args.instances, args.index, args.planner,
                       parse_workspace(args.workspace), args.time_budget, args.paper_mode)
        scenario, result, problems = plan_job(job)
    except (ValueError, OSError, IndexError) as e:
        print(f"relopush plan: error: {e}", file=sys.stderr)
        return 2
    cert = None if result.success else certify_failure(job, scenario)
    rec = record(job, result, problems, None if cert is None else cert.failure_class.value)
    if cert is not None:
        rec["failure_certificate"] = cert.detail
    if isinstance(result, Plan):
        rec["delivery_order"] = list(result.delivery_order)
    rec["validation_problems"] = problems
    if args.json:
        print(json.dumps(rec))
    else:
        for key, value in rec.items():
            print(f"{key:>20}: {value}")
    if args.plot:
        from scripts.plotting import plot_plan

        title = f"{args.instances}[{args.index}] {args.planner}: " + (
            "success" if rec["success"] else str(rec["failure_reason"]))
        plot_plan(scenario, result if isinstance(result, Plan) else None, args.plot, title)
    return 0 if rec["success"] else 1
