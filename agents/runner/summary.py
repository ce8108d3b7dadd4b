"""Summaries of records: success rate, mean (std), median, p95 and max, failures by reason.

Statistics run over the successful records only (the paper's convention); the success rate
over all. Where nothing succeeded every statistic is None, which tables print as ``-``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True, slots=True)
class Stat:
    """Distribution of one metric over the successful records (population std)."""

    n: int
    mean: float | None = None
    std: float | None = None
    median: float | None = None
    p95: float | None = None
    max: float | None = None

    @classmethod
    def of(cls, values: Iterable[float | int | None], scale: float = 1.0) -> Stat:
        """The statistics of the non-None ``values`` times ``scale``."""
        a = np.asarray([float(v) * scale for v in values if v is not None], dtype=np.float64)
        a = a[np.isfinite(a)]
        if a.size == 0:
            return cls(0)
        return cls(int(a.size), float(a.mean()), float(a.std()), float(np.median(a)),
                   float(np.percentile(a, 95)), float(a.max()))

    def cell(self, digits: int = 1) -> str:
        """``mean (std)``, or ``-`` where there is nothing."""
        if self.mean is None or self.std is None:
            return "-"
        return f"{self.mean:.{digits}f} ({self.std:.{digits}f})"

    def value(self, name: str, digits: int = 1) -> str:
        """One statistic (``median``, ``p95``, ``max``) formatted, or ``-``."""
        v = getattr(self, name)
        return "-" if v is None else f"{v:.{digits}f}"


@dataclass(frozen=True, slots=True)
class Group:
    """The summary of one group of records (e.g. one instance file x planner)."""

    key: tuple[str, ...]
    n: int
    n_success: int
    stats: dict[str, Stat]
    failures: dict[str, int]

    @property
    def success_pct(self) -> float:
        """Successes over all records [%]."""
        return 100.0 * self.n_success / self.n if self.n else 0.0

    def failures_text(self) -> str:
        """``reason count, ...`` most frequent first, or ``-``."""
        return ", ".join(f"{k} {v}" for k, v in self.failures.items()) or "-"


def _short(reason: Any) -> str:
    """A failure reason for counting: ``error: Type: message`` counts as ``error: Type``."""
    parts = str(reason).split(":", 2)
    return ":".join(parts[:2]) if parts[0] == "error" and len(parts) == 3 else str(reason)


def summarize(records: Sequence[dict[str, Any]], by: Sequence[str],
              metrics: dict[str, tuple[str, float]]) -> list[Group]:
    """Group ``records`` by the fields ``by`` (first-seen order) and reduce each group.

    Args:
        records: Runner records (``success``, ``failure_reason`` and the metric fields).
        by: Record fields that form the group key.
        metrics: Output name -> (record field, scale), e.g. ``{"T_p ms": ("planning_time_s",
            1e3)}``; statistics over the successful records.
    """
    groups: dict[tuple[str, ...], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault(tuple(str(r.get(k)) for k in by), []).append(r)
    out = []
    for key, rs in groups.items():
        ok = [r for r in rs if r.get("success")]
        stats = {name: Stat.of((r.get(field) for r in ok), scale)
                 for name, (field, scale) in metrics.items()}
        fails = Counter(_short(r.get("failure_reason")) for r in rs if not r.get("success"))
        out.append(Group(key, len(rs), len(ok), stats, dict(fails.most_common())))
    return out
