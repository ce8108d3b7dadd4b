"""The planners' clock: wall time [s] less the time numba spends preparing kernels.

A numba kernel compiles the first time it is called with new argument types. On a cold kernel
cache (a fresh clone, a fresh install, an empty ``NUMBA_CACHE_DIR``) the planner and its
certificate compile about a hundred kernels, a minute or two on a 2-core machine, once: the
results are cached on disk, and each later process loads them on first use (about a second
in all). Budgets, deadlines and reported planning times all read :func:`planning_clock`,
which stops while numba compiles or loads a kernel, so a cold cache never makes a plan fail
and neither compiling nor loading is reported as planning time. :func:`compile_seconds`
gives the compile time separately.

Two timers listen to numba's events: ``numba:compiler_lock`` (taken for every compile and
every cache load, and never on a call of a kernel that is ready) for the clock, and
``numba:compile`` (real compiles only) for :func:`compile_seconds` and the first-compile
notice. Nested events (a kernel compiling the kernels it calls) count once.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

_log = logging.getLogger(__name__)


class CompileTimer:
    """Total wall time [s] spent in the outermost of one kind of numba event, in this process."""

    def __init__(self) -> None:
        self.total_s = 0.0
        self.compiles = 0
        self._depth = 0
        self._started = 0.0
        self._on_first: list[Callable[[], None]] = []

    def on_start(self, event: Any = None) -> None:
        """A compile starts; the first one of the process runs the waiting callbacks."""
        del event
        if self._depth == 0:
            if self.compiles == 0:
                for callback in self._on_first:
                    callback()
            self._started = time.perf_counter()
        self._depth += 1

    def on_end(self, event: Any = None) -> None:
        """A compile ends; an outermost one adds its wall time to the total."""
        del event
        self._depth -= 1
        if self._depth == 0:
            self.total_s += time.perf_counter() - self._started
            self.compiles += 1

    def call_on_first(self, callback: Callable[[], None]) -> None:
        """Run ``callback`` when the first compile of this process starts."""
        self._on_first.append(callback)

    def running_s(self) -> float:
        """Compile time so far, the compile in progress included [s]."""
        now = time.perf_counter() - self._started if self._depth else 0.0
        return self.total_s + now


_PREPARING = CompileTimer()  # compiles and cache loads: kept out of the planning clock
_COMPILING = CompileTimer()  # real compiles only: reported apart


def _install() -> None:
    try:
        from numba.core import event
    except ImportError:  # no numba: nothing compiles, the clock is the wall clock
        return

    def listener(timer: CompileTimer) -> Any:
        class _Listener(event.Listener):
            def on_start(self, ev: Any) -> None:
                timer.on_start(ev)

            def on_end(self, ev: Any) -> None:
                timer.on_end(ev)

        return _Listener()

    event.register("numba:compiler_lock", listener(_PREPARING))
    event.register("numba:compile", listener(_COMPILING))
    _COMPILING.call_on_first(
        lambda: _log.info("compiling the planner's numba kernels (once; cached on disk)"))


_install()


def planning_clock() -> float:
    """A monotonic clock [s] that does not advance while numba compiles or loads a kernel."""
    return time.perf_counter() - _PREPARING.running_s()


def compile_seconds() -> float:
    """Wall time [s] this process has spent compiling numba kernels (cache loads excluded)."""
    return _COMPILING.running_s()


def on_first_compile(callback: Callable[[], None]) -> None:
    """Call ``callback`` when this process starts its first kernel compile (never if warm)."""
    _COMPILING.call_on_first(callback)
