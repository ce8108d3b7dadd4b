"""A hash of every plan's segments, to show that a change leaves plans bit-identical.

``python -m scripts.experiments.plan_hashes --instances m3 m8 --limit 20 --out A.json`` plans
the first ``--limit`` lines of each file with ReloPush at the default settings and writes
``{"m3[0]": [success, sha256 of the segments], ...}``; ``--compare A.json B.json`` prints how
many entries agree and exits 1 on any difference. Run it on the code before and after a
change (a ``git worktree`` of the old commit), warm kernel cache on both sides: a plan that
runs out of its budget differs for that reason alone.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from agents.runner.plan_jobs import BenchJob, plan_job
from planners.plan import Plan, PlanFailure
from relopush_gym.files import write_json


def segments_hash(result: Plan | PlanFailure) -> str:
    """sha256 of the kind, box, path, directions and box path of every segment (hex)."""
    h = hashlib.sha256()
    for s in result.segments if isinstance(result, Plan) else ():
        h.update(s.kind.value.encode())
        h.update(str(s.box).encode())
        h.update(np.ascontiguousarray(s.path).tobytes())
        h.update(s.direction.tobytes())
        if s.box_path is not None:
            h.update(np.ascontiguousarray(s.box_path).tobytes())
    return h.hexdigest()


def hashes(names: list[str], limit: int) -> dict[str, list[object]]:
    """``name[i]`` -> ``[success, segments hash]`` for the first ``limit`` lines of each file."""
    out: dict[str, list[object]] = {}
    for name in names:
        for i in range(limit):
            _, result, problems = plan_job(BenchJob(name, i, "relopush"))
            out[f"{name}[{i}]"] = [result.success and not problems, segments_hash(result)]
    return out


def main(argv: list[str] | None = None) -> int:
    """Write the hashes, or compare two files of them."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instances", nargs="+", default=["m3", "m8"])
    parser.add_argument("--limit", type=int, default=20)
    parser.add_argument("--out", type=Path)
    parser.add_argument("--compare", nargs=2, type=Path)
    args = parser.parse_args(argv)
    if args.compare:
        a, b = (json.loads(p.read_text()) for p in args.compare)
        same = [k for k in a if b.get(k) == a[k]]
        print(f"{len(same)}/{len(a)} plans identical; differ: "
              f"{sorted(set(a) - set(same)) or '-'}")
        return 0 if len(same) == len(a) == len(b) else 1
    result = hashes(args.instances, args.limit)
    if args.out:
        write_json(args.out, result, indent=0)
    print(f"{sum(bool(v[0]) for v in result.values())}/{len(result)} planned")
    return 0


if __name__ == "__main__":
    sys.exit(main())
