"""What the CLI says about numba compiles.

A line when a cold cache starts compiling, and the compile time reported apart from planning
time (``planners.clock`` keeps the two apart).
"""

from __future__ import annotations

import sys

from planners.clock import compile_seconds, on_first_compile

#: Printed (stderr) when the first kernel compile of a command starts.
NOTICE = ("compiling the planner's numba kernels once (about 1-2 min on a 2-core machine; "
          "cached on disk, so later runs load them in about a second); "
          "this is not counted as planning time")


def announce_compiles() -> None:
    """Print :data:`NOTICE` if, and when, this process starts compiling kernels."""
    on_first_compile(lambda: print(f"relopush: {NOTICE}", file=sys.stderr, flush=True))


def compile_row() -> tuple[str, str]:
    """``(label, value)`` of this process's kernel compile time so far."""
    return "kernel compile time [s]", f"{compile_seconds():.1f}"
