r"""Same-machine, interleaved timing of the original C++/ROS ReloPush against our planner.

Run from the repository root::

    python -m scripts.experiments.compare_original \
        --binary CATKIN_WS/devel/lib/reloPush/reloPush --cwd CATKIN_WS \
        --files m3,m4,m5,m6,m8 --n 30 --out runs/cpp/cmp_run2.jsonl

The C++ source is not part of this repository: it is fluentrobotics/ReloPush, built
separately with a two-hunk timing patch (recipe in docs/benchmarks_planner.md, "Against the
C++ original"). Instances ``--start .. --start + --n - 1`` of every ``--files`` entry are
timed on both sides:

* **C++**: one fresh process per instance, ``reloPush <file> <index> 1 proposed``, as the
  authors' script/repeat_30.sh did. The timing patch brackets the authors' "All-planning"
  stopwatch, i.e. the reloLoop() call in src/reloPush.cpp, and prints
  ``RELOPUSH_TIMING success= allplan_us= wall_us= proc_cpu_us= thread_cpu_us=`` (wall is
  CLOCK_MONOTONIC, CPU is CLOCK_PROCESS_CPUTIME_ID over that region), optionally followed by
  ``draw_wall_us= draw_cpu_us=``: the edge visualisation (``draw_paths``) that runs inside
  that region each round, summed. Process start, ROS node set-up and reading the file are
  outside it.
* **ours**: one warm process (``agents.runner.plan_jobs.warm_up()`` and one m5 plan first) with
  ``make_planner("relopush", PlannerConfig(time_budget_s=60.0))``; ``time.process_time``
  (CPU) and ``time.perf_counter`` (wall) around ``planner.plan(scenario, 60.0)`` in the
  4 x 5.2 m workspace. The plan is validated afterwards, outside the timed region.
* **order** alternates by index: even index C++ first, odd index ours first, so a load
  change hits both sides alike.

The C++ node needs a ROS master: when none answers on ``127.0.0.1:--port``, a private
``/usr/bin/rosmaster --core -p PORT`` bound to 127.0.0.1 is started, and it is stopped at
the end whatever happens.

Output: JSON lines (``meta``; one ``pair`` per instance; one ``summary`` per file; ``end``),
times in ms, NaN written as null. Each line is appended, flushed and fsynced to
``OUT.part`` as soon as it is known, so a crash keeps everything measured so far; a completed
run renames ``OUT.part`` to ``OUT`` (``os.replace``, atomic), so ``OUT`` only ever holds a
complete run.
"""

from __future__ import annotations

import argparse
import hashlib
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tqdm import tqdm

from agents.runner.output import Sink
from agents.runner.provenance import load_average, machine, machine_line
from relopush_gym.tasks.instances import PAPER_FILES, resolve_instance_file
from scripts.cli import args as a
from scripts.cli.progress import Progress
from scripts.experiments.compare_summary import (
    Record,
    format_pair,
    format_row,
    format_table,
    summarize_file,
)
from scripts.experiments.original_cpp import HOST, CppSide, ros_env, start_master, stop_master

PROG = "python -m scripts.experiments.compare_original"
BUDGET_S = 60.0  # our planner's time budget [s]; the C++ binary uses its own settings
WORKSPACE = (4.0, 5.2)  # our walls [m], as in runs/ab/ab.py and the paper benchmark
ROOT = Path(__file__).resolve().parents[1]



# --- command line ---------------------------------------------------------------------------

def _files(text: str) -> list[str]:
    """``m3,m4,...``: paper instance files by short name (keys of ``PAPER_FILES``)."""
    names = [x.strip() for x in text.split(",") if x.strip()]
    bad = [x for x in names if x not in PAPER_FILES]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown file {', '.join(map(repr, bad)) or repr(text)}; "
            f"known: {', '.join(PAPER_FILES)}")
    return names


def _parser() -> argparse.ArgumentParser:
    p = a.OneLineParser(prog=PROG, description=__doc__.split("\n\n")[0] if __doc__ else None)
    p.add_argument("--binary", type=Path, required=True,
                   help="the original reloPush executable, built with the timing patch")
    p.add_argument("--cwd", type=Path, required=True,
                   help="the catkin workspace the binary runs in")
    p.add_argument("--files", type=_files, default="m3,m4,m5,m6,m8",
                   help=f"comma-separated paper files, of {', '.join(PAPER_FILES)}")
    p.add_argument("--n", type=a.count, default=30, help="instances per file (default 30)")
    p.add_argument("--start", type=a.int_range(0), default=0,
                   help="first instance index (default 0)")
    p.add_argument("--out", type=Path, required=True, help="the JSONL file to write")
    p.add_argument("--port", type=a.int_range(1, 65535), default=11411,
                   help="port of the (private) rosmaster on 127.0.0.1 (default 11411)")
    p.add_argument("--cpp-timeout", type=a.positive, default=300.0,
                   help="kill one C++ process after this long [s] (default 300)")
    p.add_argument("--ros-home", type=Path, default=None,
                   help="ROS_HOME of the C++ side and the master (default: CWD/../roshome)")
    return p


def _n_instances(name: str) -> int:
    """Instances (non-empty lines) in paper file ``name``."""
    text = resolve_instance_file(name).read_text(encoding="utf-8")
    return sum(1 for line in text.splitlines() if line.strip())


def check(args: argparse.Namespace) -> None:
    """What argparse cannot check: the binary, the workspace and the index range.

    Raises:
        scripts.cli.args.UsageError: naming the option and the bad value.
    """
    b = args.binary
    if not b.is_file():
        raise a.UsageError(f"--binary {str(b)!r} does not exist or is not a file")
    if not os.access(b, os.X_OK):
        raise a.UsageError(f"--binary {str(b)!r} is not executable")
    if not args.cwd.is_dir():
        raise a.UsageError(f"--cwd {str(args.cwd)!r} is not a directory")
    for name in args.files:
        total = _n_instances(name)
        if args.start + args.n > total:
            raise a.UsageError(f"--start {args.start} --n {args.n} runs past the {total} "
                               f"instances of {name}")


# --- output ---------------------------------------------------------------------------------

def _jsonable(x: Any) -> Any:
    """``x`` with NaN/inf floats as None and tuples as lists (strict JSON)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    return x


class JsonlLog:
    """Strict-JSON records on the runner's ``OUT.part`` stream, renamed to ``OUT`` on commit.

    The stream is ``agents.runner.output.Sink``: whole fsynced lines, an atomic rename.
    """

    def __init__(self, path: Path) -> None:
        self._sink: Sink | None = Sink(path, [])

    def write(self, record: Record) -> None:
        """Append one record (NaN as null) and push it to disk."""
        assert self._sink is not None, "log already closed"
        self._sink.write(_jsonable(record))

    def commit(self) -> None:
        """Close and rename ``OUT.part`` to ``OUT`` (atomic)."""
        if self._sink is not None:
            self._sink.close(complete=True)
            self._sink = None

    def close(self) -> None:
        """Close without renaming (an interrupted run): the records stay in ``OUT.part``."""
        if self._sink is not None:
            part = self._sink.close(complete=False)
            self._sink = None
            print(f"run incomplete: the records so far are in {part}", file=sys.stderr)


def _say(line: str) -> None:
    """Print a line to stdout without breaking a progress bar."""
    tqdm.write(line)
    sys.stdout.flush()


# --- our side ------------------------------------------------------------------------------

class OurSide:
    """Our ReloPush in this process (planners is imported here, after the usage checks)."""

    def __init__(self) -> None:
        from planners import PlannerConfig, make_planner

        self._planner = make_planner("relopush", PlannerConfig(time_budget_s=BUDGET_S))

    def warm_up(self) -> float:
        """Load the numba kernels and caches, then plan m5 #0 once; returns the time [s]."""
        from agents.runner.plan_jobs import warm_up

        t0 = time.perf_counter()
        warm_up()
        self("m5", 0)
        return time.perf_counter() - t0

    def __call__(self, name: str, index: int) -> Record:
        """Plan instance ``index`` of ``name``; CPU and wall of ``plan()`` in ms, validated."""
        from planners.plan import Plan
        from planners.validate import validate_plan
        from relopush_gym.tasks.instances import load_scenarios

        scenario = load_scenarios(name, WORKSPACE)[index]
        w0, c0 = time.perf_counter(), time.process_time()
        result = self._planner.plan(scenario, BUDGET_S)
        c1, w1 = time.process_time(), time.perf_counter()
        rec: Record = {"success": bool(result.success), "wall_ms": (w1 - w0) * 1e3,
                       "cpu_ms": (c1 - c0) * 1e3}
        if isinstance(result, Plan):
            problems = validate_plan(scenario, result).problems
            rec.update(valid=not problems, n_problems=len(problems))
        else:
            rec.update(valid=False, reason=str(result.reason.value))
        return rec


Side = Callable[[str, int], Record]


def run_pair(cpp: Side, ours: Side, name: str, index: int) -> Record:
    """Both sides on one instance, C++ first at even ``index``, ours first at odd."""
    if index % 2 == 0:
        c = cpp(name, index)
        o = ours(name, index)
    else:
        o = ours(name, index)
        c = cpp(name, index)
    return {"type": "pair", "file": name, "instance_file": PAPER_FILES[name], "i": index,
            "order": "cpp_first" if index % 2 == 0 else "ours_first", "cpp": c, "ours": o,
            "loadavg": list(load_average())}


# --- the run --------------------------------------------------------------------------------

def tree_state(root: Path) -> Record:
    """HEAD, SHA-1 of ``git diff HEAD`` and ``git status`` of ``root`` (read-only git)."""
    def git(*argv: str) -> bytes:
        try:
            return subprocess.run(["git", "--no-optional-locks", "-C", str(root), *argv],
                                  capture_output=True, timeout=30).stdout
        except (OSError, subprocess.SubprocessError):
            return b""

    return {"head": git("rev-parse", "HEAD").decode().strip(),
            "diff_sha1": hashlib.sha1(git("diff", "HEAD")).hexdigest(),
            "status": git("status", "--porcelain", "--untracked-files=normal").decode().strip()}


def _meta(args: argparse.Namespace, master: subprocess.Popen[bytes] | None) -> Record:
    return {"type": "meta", "argv": sys.argv, "machine": machine(), "nice": os.nice(0),
            "ours_root": str(ROOT), "ours_tree_start": tree_state(ROOT),
            "cpp_exe": str(args.binary), "cpp_cwd": str(args.cwd),
            "cpp_exe_sha1": hashlib.sha1(args.binary.read_bytes()).hexdigest(),
            "ros_master": f"{HOST}:{args.port}", "private_master": master is not None,
            "ours_budget_s": BUDGET_S, "ours_workspace_m": list(WORKSPACE)}


def _load() -> str:
    return " ".join(f"{v:.2f}" for v in load_average())


def run(args: argparse.Namespace, cpp: Side, log: JsonlLog,
        master: subprocess.Popen[bytes] | None) -> list[Record]:
    """Warm up, time every pair, write and print; returns the per-file summary rows."""
    meta = _meta(args, master)
    log.write(meta)
    load0 = _load()
    _say(f"machine: {machine_line(meta['machine'])}; nice {meta['nice']}")
    _say(f"load at start: {load0}")
    _say(f"ours: {ROOT} HEAD {meta['ours_tree_start']['head'][:10]} diff "
         f"{meta['ours_tree_start']['diff_sha1'][:10]}; C++: {args.binary} sha1 "
         f"{meta['cpp_exe_sha1'][:10]}; rosmaster {meta['ros_master']} "
         f"{f'(private, pid {master.pid})' if master else '(already running)'}")
    ours = OurSide()
    _say(f"warm-up {ours.warm_up():.1f} s")
    rows = []
    with Progress(len(args.files) * args.n, "pairs", "pair", every_s=30.0) as bar:
        for name in args.files:
            pairs = []
            for i in range(args.start, args.start + args.n):
                pairs.append(run_pair(cpp, ours, name, i))
                log.write(pairs[-1])
                _say(format_pair(pairs[-1]))
                bar.update(file=name)
            rows.append(summarize_file(name, pairs))
            log.write({"type": "summary", **rows[-1]})
            _say(format_row(rows[-1]))
    end = {"type": "end", "machine": machine(), "ours_tree_end": tree_state(ROOT)}
    log.write(end)
    _say(f"\nload at start: {load0}\nload at end:   {_load()}")
    if end["ours_tree_end"] != meta["ours_tree_start"]:
        _say("WARNING: our working tree changed during the run (see the JSONL meta/end)")
    _say("")
    for line in format_table(rows):
        _say(line)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Check the arguments, start the master if needed, measure, write; see the docstring."""
    args = _parser().parse_args(argv)
    try:
        check(args)
        log = JsonlLog(args.out)
    except (a.UsageError, OSError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    ros_home = args.ros_home or args.cwd.resolve().parent / "roshome"
    env = ros_env(args.port, ros_home)
    master = None
    try:
        master = start_master(args.port, env)
        run(args, CppSide(args.binary.resolve(), args.cwd, env, args.cpp_timeout), log, master)
        log.commit()
        print(f"wrote {args.out}")
    except (RuntimeError, OSError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    finally:
        stop_master(master)
        log.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
