"""The planners' clock stops while numba compiles, so compiles never eat a planning budget."""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from planners.clock import CompileTimer, compile_seconds, on_first_compile, planning_clock


def test_planning_clock_does_not_count_a_compile() -> None:
    @njit(cache=False)
    def fresh(x: np.ndarray) -> float:  # a new function: it compiles on this first call
        return float(x.sum() * 2.0)

    c0, w0, p0 = compile_seconds(), time.perf_counter(), planning_clock()
    assert fresh(np.ones(3)) == 6.0
    dc, dw, dp = compile_seconds() - c0, time.perf_counter() - w0, planning_clock() - p0
    assert dc > 0.0
    assert 0.0 <= dp <= dw - dc + 1e-3  # the compile (and the lock around it) is not counted


def test_nested_compiles_count_once_and_the_first_calls_back() -> None:
    timer, calls = CompileTimer(), []
    timer.call_on_first(lambda: calls.append(1))
    timer.on_start()
    timer.on_start()  # a kernel compiling a kernel it calls
    timer.on_end()
    timer.on_end()
    timer.on_start()
    timer.on_end()
    assert timer.compiles == 2 and calls == [1]
    assert 0.0 <= timer.running_s() == timer.total_s


def test_on_first_compile_accepts_a_callback() -> None:
    on_first_compile(lambda: None)  # registering never compiles or fails, warm or cold
