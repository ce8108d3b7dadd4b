"""Statistics and printed lines of ``scripts.experiments.compare_original`` (C++ vs ours)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

Record = dict[str, Any]
Stats = tuple[float, float, float]


def stats(values: list[float | None]) -> Stats:
    """Mean, 95th percentile and max of the values that are not None (NaN when none)."""
    v = np.asarray([x for x in values if x is not None], float)
    if v.size == 0:
        return (math.nan,) * 3
    return float(v.mean()), float(np.percentile(v, 95)), float(v.max())


def _ratio(num: float, den: float) -> float:
    return num / den if den > 0 and math.isfinite(den) else math.nan


def summarize_file(name: str, pairs: list[Record]) -> Record:
    """One file's row: success %, CPU/wall stats [ms] and C++/ours ratios of the means.

    ``*_ms`` are (mean, p95, max) over all instances with a time (a C++ run without a
    timing line has none); ``*_succ_mean`` are means over each side's own successes (the
    paper's and the authors' log_summary convention).
    """
    cs, us = [p["cpp"] for p in pairs], [p["ours"] for p in pairs]
    n = len(pairs)
    row: Record = {"file": name, "n": n,
                   "cpp_succ_pct": 100.0 * sum(c["success"] for c in cs) / n,
                   "ours_succ_pct": 100.0 * sum(o["success"] for o in us) / n,
                   "ours_valid_pct": 100.0 * sum(o.get("valid", False) for o in us) / n,
                   "cpp_missing": sum(c["cpu_ms"] is None for c in cs),
                   "cpp_draw_cpu_ms": stats([c.get("draw_cpu_ms") for c in cs])}
    for k in ("cpu_ms", "wall_ms"):
        row[f"cpp_{k}"] = stats([c[k] for c in cs])
        row[f"ours_{k}"] = stats([o[k] for o in us])
        row[f"ratio_{k}"] = _ratio(row[f"cpp_{k}"][0], row[f"ours_{k}"][0])
        row[f"cpp_{k}_succ_mean"] = stats([c[k] for c in cs if c["success"]])[0]
        row[f"ours_{k}_succ_mean"] = stats([o[k] for o in us if o["success"]])[0]
    return row


def _ms(x: float | None) -> float:
    return math.nan if x is None else x


def format_pair(rec: Record) -> str:
    """One instance: order, each side's OK/FAIL, wall and CPU [ms]."""
    c, o = rec["cpp"], rec["ours"]
    note = "" if c["cpu_ms"] is not None else f" (no timing line, rc {c['rc']})"
    invalid = "(INVALID)" if o["success"] and not o.get("valid", True) else ""
    return (f"{rec['file']} {rec['i']:2d} {rec['order']:10s} "
            f"cpp {'OK ' if c['success'] else 'FAIL'} wall {_ms(c['wall_ms']):8.1f} "
            f"cpu {_ms(c['cpu_ms']):8.1f}{note} | ours {'OK ' if o['success'] else 'FAIL'}"
            f"{invalid} wall {o['wall_ms']:7.1f} cpu {o['cpu_ms']:7.1f}")


def format_row(r: Record) -> str:
    """One file's summary line."""
    missing = f", {r['cpp_missing']} C++ runs without timing" if r["cpp_missing"] else ""
    draw = r["cpp_draw_cpu_ms"][0]
    missing += "" if math.isnan(draw) else f", C++ visualisation {draw:.2f} ms of its CPU"
    return (f"== {r['file']}: C++ succ {r['cpp_succ_pct']:.0f}%  ours succ "
            f"{r['ours_succ_pct']:.0f}% (valid {r['ours_valid_pct']:.0f}%{missing})  CPU mean "
            f"C++ {r['cpp_cpu_ms'][0]:.1f} ours {r['ours_cpu_ms'][0]:.1f} ratio "
            f"{r['ratio_cpu_ms']:.1f}x  wall ratio {r['ratio_wall_ms']:.1f}x")


def _f3(t: Stats) -> str:
    return "/".join(f"{x:.0f}" if x >= 100 else f"{x:.1f}" for x in t)


def format_table(rows: list[Record]) -> list[str]:
    """The final table (all instances) and the means over each side's own successes."""
    hdr = (f"{'file':4s} {'C++ok':>5s} {'ours':>5s} | {'CPU C++ mean/p95/max':>22s} "
           f"{'CPU ours mean/p95/max':>22s} {'ratio':>6s} | {'wall C++ mean/p95/max':>22s} "
           f"{'wall ours mean/p95/max':>22s} {'ratio':>6s}")
    n = "/".join(sorted({str(r["n"]) for r in rows})) or "0"
    lines = [f"all {n} instances per file; times in ms; ratio = C++ mean / our mean", hdr,
             "-" * len(hdr)]
    lines += [f"{r['file']:4s} {r['cpp_succ_pct']:4.0f}% {r['ours_succ_pct']:4.0f}% | "
              f"{_f3(r['cpp_cpu_ms']):>22s} {_f3(r['ours_cpu_ms']):>22s} "
              f"{r['ratio_cpu_ms']:5.1f}x | {_f3(r['cpp_wall_ms']):>22s} "
              f"{_f3(r['ours_wall_ms']):>22s} {r['ratio_wall_ms']:5.1f}x" for r in rows]
    lines += ["", "means over each side's own successes (paper convention) [ms]: "
              "C++ / ours (ratio)"]
    for r in rows:
        parts = [f"{k[:-3].upper()} {r[f'cpp_{k}_succ_mean']:.1f} / "
                 f"{r[f'ours_{k}_succ_mean']:.1f} "
                 f"({_ratio(r[f'cpp_{k}_succ_mean'], r[f'ours_{k}_succ_mean']):.1f}x)"
                 for k in ("cpu_ms", "wall_ms")]
        lines.append(f"{r['file']:4s} " + "   ".join(parts))
    return lines
