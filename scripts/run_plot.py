"""The plot of ``relopush run --plot``: the plan beside what the car and boxes actually did.

Draws walls, start boxes, goals and the last plan (dotted; pushes red), then the executed
rear-axle path and box paths (solid) and the final box squares.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from agents.evaluation import EpisodeTrace
from planners.plan import Plan
from relopush_gym.geometry import square_corners
from relopush_gym.scenario import Scenario


def _draw_scenario(ax: Any, scenario: Scenario, plan: Plan | None) -> None:
    ws, size = scenario.workspace, scenario.box_spec.size
    ax.plot([0, ws.width, ws.width, 0, 0], [0, 0, ws.height, ws.height, 0], "k-", lw=2)
    for c in square_corners(scenario.goal_poses(), size):
        ax.fill(c[:, 0], c[:, 1], fc="none", ec="green", lw=1.5, ls="--")
    for c, b in zip(square_corners(scenario.box_poses(), size), scenario.boxes, strict=True):
        ax.fill(c[:, 0], c[:, 1], fc="orange", ec="k", alpha=0.5)
        ax.annotate(b.name, (c[:, 0].mean(), c[:, 1].mean()), ha="center", va="center",
                    fontsize=7)
    for seg in plan.segments if plan is not None else ():
        style = dict(color="tab:red", lw=1.6) if seg.pushing else dict(color="tab:blue", lw=0.9)
        ax.plot(seg.path[:, 0], seg.path[:, 1], ls=":", **style)


def plot_execution(scenario: Scenario, plan: Plan | None, trace: EpisodeTrace,
                   path: Path) -> None:
    """Write a png: scenario, the last plan (dotted) and the executed paths (solid).

    Args:
        scenario: The episode's scenario (start poses).
        plan: The last plan the expert followed, or None.
        trace: The executed episode.
        path: Output png; written atomically.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 6.5))
    _draw_scenario(ax, scenario, plan)
    r = trace.robot_path
    ax.plot(r[:, 0], r[:, 1], color="0.2", lw=1.0, label="rear axle (executed)")
    for i in range(trace.box_paths.shape[1]):
        b = trace.box_paths[:, i]
        ax.plot(b[:, 0], b[:, 1], color="tab:orange", lw=1.2)
    final = square_corners(trace.box_paths[-1], scenario.box_spec.size)
    for c in final:
        ax.fill(c[:, 0], c[:, 1], fc="tab:orange", ec="k")
    m = trace.metrics
    ax.set_title(f"success={m.success}  T_e={m.execution_time_s:.0f} s  "
                 f"losses={m.n_contact_losses}  re-plans={m.n_replans}", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper right", fontsize=7)
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_name(path.stem + ".part" + path.suffix)
    fig.savefig(part, dpi=120, bbox_inches="tight")
    plt.close(fig)
    os.replace(part, path)
