"""Success and failure modes of ``relopush eval`` records, one line per JSONL file.

    python -m scripts.experiments.failure_modes RECORDS.jsonl ... [--json OUT.json]

Per file: episodes, successes, the successes' median simulated time and contact losses, and
the failures counted by how many boxes end within 5 cm of their goal, whether the car
touched a wall, and how many boxes were never touched (final yaw error exactly 0, as an
untouched box keeps its pose).
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np


def summary(path: Path) -> dict[str, Any]:
    """The figures of one records file."""
    recs = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    ok = [r for r in recs if r["success"]]
    bad = [r for r in recs if not r["success"]]
    near = Counter(int(sum(e <= 0.05 for e in r["final_position_errors_m"])) for r in bad)
    untouched = Counter(int(sum(y == 0.0 for y in r["final_yaw_errors_rad"])) for r in bad)
    n_boxes = len(recs[0]["final_position_errors_m"]) if recs else 0
    return {"file": str(path), "policy": recs[0]["policy"] if recs else "", "episodes": len(recs),
            "successes": len(ok), "success_rate": len(ok) / max(len(recs), 1),
            "seeds": [recs[0]["seed"], recs[-1]["seed"]] if recs else [],
            "n_boxes": n_boxes,
            "median_time_s_successes": float(np.median([r["execution_time_s"] for r in ok]))
            if ok else None,
            "mean_contact_losses": float(np.mean([r["n_contact_losses"] for r in recs]))
            if recs else None,
            "failures_boxes_within_5cm": dict(sorted(near.items())),
            "failures_wall_touched": sum(r["wall_contact_steps"] > 0 for r in bad),
            "failures_untouched_boxes": dict(sorted(untouched.items()))}


def main() -> int:
    """Print one summary line per file (and write them as JSON with ``--json``)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("files", nargs="+", type=Path)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    rows = [summary(p) for p in args.files]
    for r in rows:
        print(f"{r['file']}: {r['successes']}/{r['episodes']} ({100 * r['success_rate']:.1f} %),"
              f" seeds {r['seeds']}, median time {r['median_time_s_successes']}, failures: "
              f"boxes within 5 cm {r['failures_boxes_within_5cm']}, wall "
              f"{r['failures_wall_touched']}, untouched boxes {r['failures_untouched_boxes']}")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
