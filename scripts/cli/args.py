"""Argument validators every ``relopush`` command uses: one line naming the bad value, exit 2.

Type functions (``type=`` of argparse) check single values as they are parsed; the
``check_*`` functions check what needs several arguments or the file system, and raise
:class:`UsageError`, which ``scripts.cli`` prints as one line before exiting with 2. Both run
before anything is planned, simulated or written.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn


class UsageError(ValueError):
    """A bad command line; the message names the option and the value."""


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr (no usage block), exit 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``prog: error: message`` and exit 2."""
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _number(text: str, kind: Callable[[str], Any]) -> Any:
    try:
        value = kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a{'n integer' if kind is int else ' number'}: "
                                         f"{text!r}") from None
    if isinstance(value, float) and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def int_range(lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """An int type in ``[lo, hi]`` (either end open when None)."""
    def parse(text: str) -> int:
        v = int(_number(text, int))
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"must be {_span(lo, hi)}, got {v}")
        return v

    parse.__name__ = "integer"
    return parse


def int_pair(lo: int = 1) -> Callable[[str], tuple[int, int]]:
    """``LO,HI`` (or one ``N`` for ``N,N``): two ints with ``lo <= LO <= HI``."""
    def parse(text: str) -> tuple[int, int]:
        first, _, second = text.partition(",")
        a = int(_number(first, int))
        b = int(_number(second, int)) if second else a
        if not lo <= a <= b:
            raise argparse.ArgumentTypeError(f"must be LO,HI with {lo} <= LO <= HI, got {text!r}")
        return a, b

    parse.__name__ = "LO,HI"
    return parse


def float_range(lo: float | None = None, hi: float | None = None,
                lo_open: bool = False) -> Callable[[str], float]:
    """A finite float type in ``[lo, hi]`` (``(lo, hi]`` when ``lo_open``)."""
    def parse(text: str) -> float:
        v = float(_number(text, float))
        low_bad = lo is not None and (v <= lo if lo_open else v < lo)
        if low_bad or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"must be {_span(lo, hi, lo_open)}, got {text}")
        return v

    parse.__name__ = "number"
    return parse


def _span(lo: float | None, hi: float | None, lo_open: bool = False) -> str:
    if hi is None:
        return f"{'>' if lo_open else '>='} {lo}"
    if lo is None:
        return f"<= {hi}"
    return f"in {'(' if lo_open else '['}{lo}, {hi}]"


#: Common types: a seed >= 0, a count >= 1, a positive finite time or factor.
seed = int_range(0, 2**32 - 1)
count = int_range(1)
positive = float_range(0.0, lo_open=True)


def env_id(text: str) -> str:
    """A ReloPush env id registered with Gymnasium (a paper id or a learning id)."""
    from relopush_gym import ENV_IDS

    if text not in ENV_IDS:
        raise argparse.ArgumentTypeError(f"unknown env {text!r}; known: {', '.join(ENV_IDS)}")
    return text


def cruise_speed(text: str) -> float:
    """A cruise speed in (0, the car's max speed] [m/s]."""
    from relopush_gym.specs import CarSpec

    return float_range(0.0, CarSpec().max_speed, lo_open=True)(text)


def instances(text: str) -> Any:
    """An instance file (``m2`` .. ``m8`` or a path) that exists, parses and is not empty."""
    from agents.runner import instance_ref

    try:
        return instance_ref(text)
    except (OSError, ValueError) as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def workspace(text: str) -> tuple[float, float]:
    """``WIDTHxHEIGHT`` in metres, e.g. ``4x5.2`` -> ``(4.0, 5.2)``."""
    from relopush_gym.specs import Workspace

    try:
        w, h = (float(v) for v in text.lower().split("x"))
        Workspace(w, h)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"workspace must look like 4x5.2 with sizes in range, "
                                         f"got {text!r} ({e})") from None
    return w, h


def media_path(text: str) -> Path:
    """An output file for a plot or video: not a directory, device or unwritable folder."""
    from agents.runner import OutputError, check_out_path

    try:
        return check_out_path(text, force=True)
    except OutputError as e:
        raise argparse.ArgumentTypeError(str(e).replace("--out ", "")) from None


def add_run_arguments(parser: argparse.ArgumentParser, default_out: str | None = None) -> None:
    """``--out``, ``--resume``, ``--force``, ``--workers`` and ``--backend`` (runner commands)."""
    parser.add_argument("--out", required=default_out is None, default=default_out,
                        help="JSON-lines output file (a new path or a regular file)")
    parser.add_argument("--resume", action="store_true",
                        help="skip the jobs already in --out (or its .part file)")
    parser.add_argument("--force", action="store_true", help="replace an existing --out")
    parser.add_argument("--workers", type=int_range(), default=1,
                        help="parallel workers (at most the cores for processes)")
    parser.add_argument("--backend", choices=["process", "ray"], default="process",
                        help="process pool, or Ray (RAY_ADDRESS joins a cluster)")


def check_run_arguments(args: argparse.Namespace) -> None:
    """Check ``--out`` and ``--workers`` against the file system and the backend."""
    from agents.runner import OutputError, check_out_path
    from agents.runner.backends import check_workers

    try:
        check_workers(args.workers, args.backend)
        check_out_path(args.out, args.resume, args.force)
    except (OutputError, ValueError) as e:
        raise UsageError(str(e)) from None
    if args.backend == "ray":
        import importlib.util

        if importlib.util.find_spec("ray") is None:
            raise UsageError("--backend ray needs Ray: pip install 'relopush[ray]'")


def check_index(index: int | None, inst: Any, option: str = "--index") -> None:
    """``index`` needs ``--instances`` and must be one of its lines."""
    if index is None:
        return
    if inst is None:
        raise UsageError(f"{option} {index} needs --instances")
    if not 0 <= index < inst.n_lines:
        raise UsageError(f"{option} {index} outside 0..{inst.n_lines - 1} of {inst.name}")
