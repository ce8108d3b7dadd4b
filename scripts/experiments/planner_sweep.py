"""Planner sweeps: random instance files from the env's generator, and validation sweeps.

``python -m scripts.experiments.planner_sweep random --boxes 3 5 7 9 --n 30 --seed 9 --out-dir DIR``
writes ``DIR/random_<k>.txt`` in the paper's instance format (``relopush_gym.tasks.layouts``).

``python -m scripts.experiments.planner_sweep validate --instances m2 ... DIR/random_3.txt --out F``
plans every instance with ReloPush, replays each plan with ``validate_plan`` and prints, per
file, how many plans there were, how many are valid, the violations found and the deepest
penetration of any box or wall on the validator's filled-in poses.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from agents.runner.plan_jobs import BenchJob, plan_job, warm_up
from agents.runner.provenance import machine_line
from planners.plan import Plan
from planners.validate import validate_plan
from relopush_gym.files import atomic_path
from relopush_gym.tasks.instances import dump_instances, load_scenarios
from relopush_gym.tasks.layouts import RandomLayoutParams, random_scenario


def write_random(boxes: list[int], n: int, seed: int, out_dir: Path) -> list[Path]:
    """``n`` random layouts per box count, one file each; returns the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for k in boxes:
        rng = np.random.default_rng([seed, k])
        scenarios = [random_scenario(rng, RandomLayoutParams(n_boxes=k)) for _ in range(n)]
        path = out_dir / f"random_{k}.txt"
        dump_instances(scenarios, path)
        paths.append(path)
    return paths


def _validate_one(name: str, index: int) -> dict[str, Any]:
    scenario, result, _ = plan_job(BenchJob(name, index, "relopush"))
    rec: dict[str, Any] = {"instance_file": name, "index": index, "planned": result.success}
    if isinstance(result, Plan):
        rep = validate_plan(scenario, result)
        rec.update(valid=rep.ok, violations=sorted(v.value for v in rep.violations),
                   max_penetration_m=rep.max_penetration_m, n_poses=rep.n_poses)
    return rec


def _summary(records: list[dict[str, Any]]) -> None:
    print(f"{'instances':<28}{'n':>5}{'planned':>9}{'valid':>7}{'max pen mm':>12}  violations")
    for name in dict.fromkeys(r["instance_file"] for r in records):
        rs = [r for r in records if r["instance_file"] == name]
        planned = [r for r in rs if r["planned"]]
        viol = Counter(v for r in planned for v in r["violations"])
        pen = max((r["max_penetration_m"] for r in planned), default=0.0)
        print(f"{name:<28}{len(rs):>5}{len(planned):>9}{sum(r['valid'] for r in planned):>7}"
              f"{1e3 * pen:>12.4f}  {dict(viol) or '-'}")


def main(argv: list[str] | None = None) -> int:
    """Entry point; see the module docstring."""
    ap = argparse.ArgumentParser(prog="planner_sweep")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("random")
    r.add_argument("--boxes", type=int, nargs="+", default=[3, 5, 7, 9])
    r.add_argument("--n", type=int, default=30)
    r.add_argument("--seed", type=int, default=9)
    r.add_argument("--out-dir", required=True)
    v = sub.add_parser("validate")
    v.add_argument("--instances", nargs="+", required=True)
    v.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    if args.cmd == "random":
        for p in write_random(args.boxes, args.n, args.seed, Path(args.out_dir)):
            print(p)
        return 0
    print(f"machine: {machine_line()}")
    warm_up()
    jobs = [(name, i) for name in args.instances
            for i in range(len(load_scenarios(name, (4.0, 5.2))))]
    records = []
    with atomic_path(args.out) as tmp, open(tmp, "w", encoding="utf-8") as out:
        for name, i in tqdm(jobs, desc="validate", unit="plan"):
            rec = _validate_one(name, i)
            out.write(json.dumps(rec) + "\n")
            records.append(rec)
    _summary(records)
    print(f"loadavg after: {machine_line()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
