"""Quick planner experiments on a chosen set of instance lines (the hard ones).

``python -m scripts.experiments.planner_sweep_hard collect --records R.jsonl ... --out hard.txt``
writes the ``file index`` lines of every ``planner_failure`` in ``relopush bench`` records.

``python -m scripts.experiments.planner_sweep_hard run --cases hard.txt --budget 60
--set max_parks=6 --out F.jsonl`` plans each listed line with ReloPush (``PlannerConfig``
fields overridden by ``--set``), validates every plan with ``validate_plan`` and prints, per
instance file, how
many were solved with valid plans, and the CPU and wall-clock planning times (mean / p95 /
max over the solved ones). ``--cases`` also accepts instance files (every line is a case).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.runner.plan_jobs import warm_up
from agents.runner.provenance import machine_line
from planners.config import PlannerConfig
from planners.plan import Plan
from planners.relopush.planner import ReloPushPlanner
from planners.validate import validate_plan
from relopush_gym.tasks.instances import load_scenarios


def read_cases(specs: list[str]) -> list[tuple[str, int]]:
    """``(file, index)`` pairs: lines of a cases file, or every line of an instance file."""
    out: list[tuple[str, int]] = []
    for spec in specs:
        text = Path(spec).read_text().split("\n") if Path(spec).suffix == ".cases" else None
        if text is None:
            out += [(spec, i) for i in range(len(load_scenarios(spec, (4.0, 5.2))))]
            continue
        for line in text:
            if line.strip():
                name, idx = line.split()
                out.append((name, int(idx)))
    return out


def _value(text: str) -> Any:
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)


def run_case(planner: ReloPushPlanner, name: str, index: int, budget: float
             ) -> dict[str, Any]:
    """Plan and validate one case; CPU and wall-clock planning time."""
    scenario = load_scenarios(name, (4.0, 5.2))[index]
    c0, w0 = time.process_time(), time.perf_counter()
    result = planner.plan(scenario, budget)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    rec: dict[str, Any] = {"instance_file": name, "index": index, "cpu_s": cpu, "wall_s": wall,
                           "planned": result.success, "valid": False}
    if isinstance(result, Plan):
        rep = validate_plan(scenario, result)
        rec.update(valid=rep.ok, problems=[str(p) for p in rep.problems][:3],
                   n_blocker_removals=result.metrics.n_blocker_removals)
    else:
        rec.update(reason=result.reason.value, detail=result.detail)
    return rec


def _stats(v: list[float]) -> str:
    if not v:
        return "-"
    a = 1e3 * np.asarray(v)
    return f"{a.mean():.0f} / {np.percentile(a, 95):.0f} / {a.max():.0f}"


def summary(records: list[dict[str, Any]]) -> list[str]:
    """Per file: solved (valid) of n, CPU and wall ms mean / p95 / max over solved."""
    lines = [f"{'instances':<26}{'n':>4}{'solved':>8}  {'cpu ms mean/p95/max':<22}"
             f"{'wall ms mean/p95/max':<22}failures"]
    for name in dict.fromkeys(r["instance_file"] for r in records):
        rs = [r for r in records if r["instance_file"] == name]
        ok = [r for r in rs if r["valid"]]
        bad: dict[str, int] = {}
        for r in rs:
            if not r["valid"]:
                key = r.get("reason", "invalid_plan")
                bad[key] = bad.get(key, 0) + 1
        lines.append(f"{name:<26}{len(rs):>4}{len(ok):>8}  "
                     f"{_stats([r['cpu_s'] for r in ok]):<22}"
                     f"{_stats([r['wall_s'] for r in ok]):<22}{bad or '-'}")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Entry point; see the module docstring."""
    ap = argparse.ArgumentParser(prog="planner_sweep_hard")
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collect")
    c.add_argument("--records", nargs="+", required=True)
    c.add_argument("--out", required=True)
    r = sub.add_parser("run")
    r.add_argument("--cases", nargs="+", required=True)
    r.add_argument("--budget", type=float, default=60.0)
    r.add_argument("--set", nargs="*", default=[], help="PlannerConfig field=value")
    r.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    if args.cmd == "collect":
        recs = [json.loads(line) for f in args.records for line in Path(f).read_text().split("\n")
                if line.strip()]
        hard = [f"{x['instance_file']} {x['index']}" for x in recs
                if x.get("failure_class") == "planner_failure"]
        Path(args.out).write_text("".join(h + "\n" for h in hard))
        print(f"{len(hard)} planner failures -> {args.out}")
        return 0
    changes = dict(kv.split("=", 1) for kv in args.set)
    config = PlannerConfig(time_budget_s=args.budget).with_(
        **{k: _value(v) for k, v in changes.items()})
    print(f"machine: {machine_line()}")
    print(f"budget {args.budget} s; overrides {changes or '-'}")
    warm_up()
    planner = ReloPushPlanner(config)
    records = []
    with open(args.out, "w", encoding="utf-8") as out:
        for name, i in read_cases(args.cases):
            rec = run_case(planner, name, i, args.budget)
            out.write(json.dumps(rec) + "\n")
            out.flush()
            records.append(rec)
    print("\n".join(summary(records)))
    print(f"total cpu {sum(r['cpu_s'] for r in records):.1f} s; "
          f"loadavg after: {machine_line()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
