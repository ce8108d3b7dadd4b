"""``relopush reproduce [--quick]``: rerun the paper's evaluation and write docs/results.md.

Runs, on the experiment runner (one JSON-lines file per stage under ``--results``):

1. Tables I-II: ReloPush on every paper file, NPR and MP on the first lines of each;
2. expert execution: the closed-loop expert plans and executes paper instances in physics;
3. Table III (simulated): ReloPush, NPR and MP plans executed open loop on instances that
   all three solved (as the paper chose its real-robot instances);
4. random layouts: the expert on ``ReloPush-Random-v0`` with several box counts;

then draws Fig. 4 (planning time against the number of boxes), Fig. 5-style path plots and
an executed episode into ``--figures`` and writes ``--doc``. ``--quick`` runs fewer instances
(under 10 minutes on a 2-core machine); the full run stays under 30 minutes there.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from agents.evaluation import EvalSpec
from agents.expert import expert_config
from agents.runner import Job, instance_ref, run_jobs
from agents.runner.builtin import episode_jobs, plan_jobs
from agents.runner.provenance import code, machine
from scripts.cli import args as a
from scripts.cli.progress import Progress
from scripts.cli.reproduce_run import FULL, QUICK, Run, Sizes, Stage

WORKSPACE = (4.0, 5.2)
FILES = ("m2", "m3", "m4", "m5", "m6", "m8")
REPRODUCED_FILES = ("m3", "m4", "m5", "m6", "m8")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush reproduce``."""
    parser.add_argument("--quick", action="store_true", help="fewer instances (< 10 min)")
    parser.add_argument("--workers", type=a.int_range(), default=2,
                        help="parallel workers (at most the cores for processes)")
    parser.add_argument("--backend", choices=["process", "ray"], default="process")
    parser.add_argument("--results", type=Path, default=Path("out/reproduce"),
                        help="folder for the stages' JSON lines")
    parser.add_argument("--doc", type=a.media_path, default=Path("docs/results.md"),
                        help="the page to write (atomically)")
    parser.add_argument("--figures", type=Path, default=Path("docs/figures"),
                        help="folder for the figures (its older results_*.png are removed)")
    parser.add_argument("--resume", action="store_true",
                        help="reuse the finished jobs of an earlier run of the same mode")


def check(args: argparse.Namespace) -> None:
    """Workers, and folders that are folders."""
    from agents.runner.backends import check_workers

    try:
        check_workers(args.workers, args.backend)
    except ValueError as e:
        raise a.UsageError(str(e)) from None
    for option, path in (("--results", args.results), ("--figures", args.figures)):
        if path.exists() and not path.is_dir():
            raise a.UsageError(f"{option} {path} is not a directory")
    a.check_run_arguments(argparse.Namespace(
        out=args.results / "check.jsonl", resume=True, force=False, workers=args.workers,
        backend=args.backend))


def _episodes(env_id: str, inst: Any, lines: list[int], planner: str, closed_loop: bool,
              budget: float) -> list[Job]:
    spec = EvalSpec(env_id, max(lines) + 1, seed=0, instances=inst.path, planner=planner,
                    expert=expert_config(time_budget_s=budget, closed_loop=closed_loop))
    return [j for j in episode_jobs(spec, inst) if j.index in lines]


def _table3_lines(bench: list[dict[str, Any]], file: str, n: int) -> list[int]:
    """The first ``n`` lines of ``file`` that every planner solved in the bench stages."""
    solved: dict[int, set[str]] = {}
    for r in bench:
        if r["instance_file"] == file and r["success"]:
            solved.setdefault(r["index"], set()).add(r["planner"])
    return sorted(k for k, p in solved.items() if len(p) == 3)[:n]


def stage_jobs(name: str, sizes: Sizes, bench: list[dict[str, Any]]) -> list[Job]:
    """The jobs of one stage (Table III's depend on the bench stages' records)."""
    refs = {f: instance_ref(f) for f in FILES}
    if name == "tables_relopush":
        return plan_jobs([refs[f] for f in FILES], ["relopush"], sizes.relopush_lines,
                         WORKSPACE, 10.0, False)
    if name == "tables_baselines":
        return plan_jobs([refs[f] for f in REPRODUCED_FILES], ["npr", "mp"], sizes.baseline_lines,
                         WORKSPACE, sizes.baseline_budget_s, False)
    if name == "expert":
        return [j for f in FILES for j in _episodes(
            f"ReloPush-{f}-v0", refs[f], list(range(sizes.expert_lines)), "relopush", True,
            10.0)]
    if name == "table3":
        jobs = []
        for f in REPRODUCED_FILES:
            lines = _table3_lines(bench, f, sizes.table3_lines)
            for p in ("relopush", "npr", "mp") if lines else ():
                jobs += _episodes(f"ReloPush-{f}-v0", refs[f], lines, p, False,
                                  sizes.baseline_budget_s)
        return jobs
    jobs = []
    for n in sizes.random_boxes:
        spec = EvalSpec("ReloPush-Random-v0", sizes.random_seeds, seed=1000 * n,
                        env_kwargs=(("n_boxes", n),), expert=expert_config())
        jobs += episode_jobs(spec, None)
    return jobs


STAGES = ("tables_relopush", "tables_baselines", "expert", "table3", "random")


def run_stage(name: str, args: argparse.Namespace, sizes: Sizes,
              bench: list[dict[str, Any]]) -> Stage:
    """Run one stage on the runner; print one line when it ends."""
    jobs = stage_jobs(name, sizes, bench)
    stage = Stage(name)
    if not jobs:
        print(f"{name}: no jobs (no instance that every planner solved)")
        return stage
    out = args.results / sizes.name / f"{name}.jsonl"
    t0 = time.perf_counter()
    with Progress(len(jobs), name) as bar:
        s = run_jobs(jobs, out, args.backend, args.workers, resume=args.resume,
                     force=not args.resume, on_record=bar.update)
    stage.records, stage.out, stage.n_resumed = s.records, s.out, s.n_resumed
    stage.wall_s = time.perf_counter() - t0
    print(f"{name}: {len(jobs)} jobs ({s.n_resumed} resumed, {s.n_failed} failed) in "
          f"{stage.wall_s:.0f} s -> {s.out}")
    return stage


def main(args: argparse.Namespace) -> int:
    """Run every stage, draw the figures, write the page."""
    from scripts.cli.reproduce_figures import draw_all
    from scripts.cli.reproduce_report import write_page

    sizes = QUICK if args.quick else FULL
    t0, m0 = time.perf_counter(), machine()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    stages: dict[str, Stage] = {}
    for name in STAGES:
        bench = [r for s in stages.values() if s.name.startswith("tables") for r in s.records]
        stages[name] = run_stage(name, args, sizes, bench)
    run = Run(sizes, stages, started, code(), m0, args.workers, args.backend)
    figures = draw_all(run, args.figures)
    run.wall_s, run.machine_after = time.perf_counter() - t0, machine()
    write_page(run, figures, args.doc)
    print(f"wrote {args.doc} and {len(figures)} figures in {args.figures} "
          f"({run.wall_s / 60:.1f} min)")
    return 0
