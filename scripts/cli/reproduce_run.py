"""The values of one ``relopush reproduce`` run: its sizes, its stages and what they made."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass(frozen=True, slots=True)
class Sizes:
    """How much each stage runs (``--quick`` or full)."""

    name: str
    relopush_lines: int | None
    baseline_lines: int
    baseline_budget_s: float
    expert_lines: int
    table3_lines: int
    random_boxes: tuple[int, ...]
    random_seeds: int


QUICK = Sizes("quick", 20, 2, 30.0, 3, 1, (3, 5), 3)
FULL = Sizes("full", None, 10, 30.0, 20, 3, (2, 4, 6, 8), 10)


@dataclass
class Stage:
    """One runner run of the reproduction and what it produced."""

    name: str
    records: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0
    out: Path | None = None
    n_resumed: int = 0


@dataclass
class Run:
    """Everything the page reports about one reproduction run."""

    sizes: Sizes
    stages: dict[str, Stage]
    started: str
    code: dict[str, Any]
    machine_before: dict[str, Any]
    workers: int
    backend: str
    wall_s: float = 0.0
    machine_after: dict[str, Any] = field(default_factory=dict)

    @property
    def run_id(self) -> str:
        """When and at which commit this run started."""
        return f"{self.started} @ {str(self.code['git_commit'])[:12]}"

    def records(self, stage: str) -> list[dict[str, Any]]:
        """One stage's records (none if it had no jobs)."""
        return self.stages[stage].records if stage in self.stages else []

    def bench_records(self) -> list[dict[str, Any]]:
        """The planning records (Tables I-II, Fig. 4)."""
        return self.records("tables_relopush") + self.records("tables_baselines")
