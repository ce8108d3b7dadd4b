"""The benchmark helpers measure something real and describe the machine."""

from __future__ import annotations

import sys

import pytest

from scripts.cli.env_throughput import interleaved, pusht_rate, render_rate, step_rate


def test_rates_are_positive_and_finite() -> None:
    assert 0 < step_rate("ReloPush-m3-v0", 50) < 1e7
    assert 0 < render_rate("ReloPush-m2-v0", 5) < 1e7


def test_interleaved_runs_round_robin() -> None:
    order: list[str] = []
    values = iter([1.0, 10.0, 3.0, 30.0, 2.0, 20.0])
    rates = interleaved([("a", lambda: next(values)), ("b", lambda: next(values))], 3,
                        progress=order.append)
    assert order == ["a", "b"] * 3
    assert [(r.name, r.median, r.runs) for r in rates] == [
        ("a", 2.0, (1.0, 3.0, 2.0)), ("b", 20.0, (10.0, 30.0, 20.0))]


def test_pusht_rate_reports_a_broken_interpreter() -> None:
    with pytest.raises(RuntimeError, match="PushT benchmark failed"):
        pusht_rate(sys.executable, 10)  # the project venv has no gym_pusht
