"""The figures of ``relopush reproduce``: Fig. 4, Fig. 5-style plans, an executed episode.

Every figure is drawn from this run (its records, or plans and an episode computed now),
carries the run's id in its title and is written atomically; figures of earlier runs that
this run did not redraw are removed, so the page never shows a stale one.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from agents.runner.summary import summarize  # noqa: E402
from scripts.cli import paper_values as pv  # noqa: E402
from scripts.cli.plotting import plot_execution, plot_plan, save_figure  # noqa: E402

if TYPE_CHECKING:
    from scripts.cli.reproduce_run import Run

PREFIX = "results_"
N_BOXES = {"m2": 2, "m3": 3, "m4": 4, "m5": 5, "m6": 6, "m8": 8}
COLOURS = {"relopush": "tab:red", "npr": "tab:blue", "mp": "tab:green"}
LABELS = {"relopush": "ReloPush", "npr": "NPR", "mp": "MP"}
Figures = dict[str, tuple[Path, str]]


def fig4(run: Run, folder: Path) -> tuple[Path, str]:
    """Mean planning time (std bars) of successes against the box count, log scale."""
    groups = summarize(run.bench_records(), ("instance_file", "planner"),
                       {"T_p": ("planning_time_s", 1e3)})
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for planner in pv.PLANNERS:
        pts = sorted((N_BOXES[g.key[0]], s.mean, s.std or 0.0) for g in groups
                     if g.key[1] == planner and (s := g.stats["T_p"]).mean is not None)
        if pts:
            ax.errorbar([p[0] for p in pts], [p[1] for p in pts],
                        yerr=[p[2] for p in pts], color=COLOURS[planner], marker="o",
                        capsize=3, label=f"{LABELS[planner]} (ours)")
        paper = [(N_BOXES[f], c[0]) for f in pv.SCENARIOS
                 if (c := pv.T_P_MS[f][pv.PLANNERS.index(planner)]) is not None]
        ax.plot([x for x, _ in paper], [y for _, y in paper], color=COLOURS[planner],
                ls="--", marker="s", mfc="none", alpha=0.6, label=f"{LABELS[planner]} (paper)")
    ax.set_yscale("log")
    ax.set_xlabel("number of boxes m")
    ax.set_ylabel("planning time T_p [ms] (successes)")
    ax.set_title(f"Fig. 4: planning time vs boxes; run {run.run_id}", fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    path = folder / f"{PREFIX}fig4_planning_time.png"
    save_figure(fig, path)
    return path, ("Fig. 4: mean planning time of successful plans (bars: std) against the "
                  "number of boxes, log scale; solid ours, dashed the paper's")


def _pick_line(run: Run, file: str) -> int:
    solved: dict[int, set[str]] = {}
    for r in run.bench_records():
        if r["instance_file"] == file and r["success"]:
            solved.setdefault(r["index"], set()).add(r["planner"])
    for want in ({"relopush", "mp"}, {"relopush"}):
        lines = sorted(k for k, p in solved.items() if want <= p)
        if lines:
            return lines[0]
    return 0


def fig5(run: Run, folder: Path, file: str) -> tuple[Path, str]:
    """One instance planned now by every planner, side by side (Fig. 5 style)."""
    from agents.runner import instance_ref
    from agents.runner.plan_jobs import BenchJob, plan_job
    from planners.plan import Plan

    k, inst = _pick_line(run, file), instance_ref(file)
    fig, axes = plt.subplots(1, 3, figsize=(14.0, 6.2))
    for ax, planner in zip(axes, pv.PLANNERS, strict=True):
        budget = 10.0 if planner == "relopush" else run.sizes.baseline_budget_s
        scenario, result, problems = plan_job(BenchJob(inst.path, k, planner, (4.0, 5.2),
                                                       budget, False))
        ok = isinstance(result, Plan) and not problems
        state = (f"L_p {result.metrics.push_length_m:.1f} m, L_t "
                 f"{result.metrics.total_length_m:.1f} m" if isinstance(result, Plan)
                 else f"failed: {result.reason.value}")
        plot_plan(scenario, result if isinstance(result, Plan) and ok else None, None,
                  f"{LABELS[planner]}: {state}", ax=ax)
    fig.suptitle(f"Fig. 5 style: {file} line {k}; run {run.run_id}", fontsize=9)
    path = folder / f"{PREFIX}fig5_{file}.png"
    save_figure(fig, path)
    return path, (f"Fig. 5 style: {file} line {k} planned by ReloPush, NPR and MP in this "
                  f"run (thick: pushes; a failed planner shows the scene only)")


def execution(run: Run, folder: Path, file: str) -> tuple[Path, str]:
    """The closed-loop expert executing ``file`` line 0 in physics."""
    import gymnasium as gym

    from agents.evaluation import run_episode
    from agents.expert import ReloPushExpert, execution_planner, expert_config
    from agents.runner import instance_ref
    from relopush_gym.tasks.instances import load_instances

    scenario = load_instances(instance_ref(file).path)[0]
    env: Any = gym.make(f"ReloPush-{file}-v0")
    config = expert_config()
    expert = ReloPushExpert(env, execution_planner("relopush", config), config)
    trace = run_episode(env, expert, seed=0, options={"scenario": scenario})
    start = env.unwrapped.scenario
    env.close()
    path = folder / f"{PREFIX}execution_{file}.png"
    plot_execution(start, expert.plan, trace, path, f"{file} line 0; run {run.run_id}")
    return path, (f"Expert execution of {file} line 0 in physics in this run: planned "
                  f"(colours) and executed (dashed car, orange boxes) paths")


def draw_all(run: Run, folder: Path) -> Figures:
    """Every figure of the page; removes this folder's older ``results_*`` figures."""
    folder.mkdir(parents=True, exist_ok=True)
    figures: Figures = {"fig4": fig4(run, folder), "fig5_m6": fig5(run, folder, "m6"),
                        "fig5_m4": fig5(run, folder, "m4"),
                        "execution_m8": execution(run, folder, "m8")}
    written = {p for p, _ in figures.values()}
    for old in folder.glob(f"{PREFIX}*.png"):
        if old not in written:
            old.unlink()
    return figures
