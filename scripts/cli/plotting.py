"""Matplotlib figures of a scenario and its plan, in the style of the paper's Fig. 5.

:func:`plot_plan` draws boxes at their start (filled) and final poses (outlined), goals (dashed),
the rear-axle path (approaches thin grey, pushes thick and coloured by kind) and the pushed
boxes' centre paths. :func:`plot_execution` (``relopush run --plot``) adds what the car and the
boxes actually did in physics. Files are written atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon, Rectangle  # noqa: E402

from planners.plan import Plan, SegmentKind  # noqa: E402
from relopush_gym.files import atomic_path
from relopush_gym.geometry import square_corners  # noqa: E402
from relopush_gym.tasks.scenario import Scenario, robot_corners  # noqa: E402

if TYPE_CHECKING:
    from agents.evaluation import EpisodeTrace

_COLOURS = {SegmentKind.DELIVER: "tab:red", SegmentKind.PRERELOCATE: "tab:orange",
            SegmentKind.CLEAR_BLOCKER: "tab:purple", SegmentKind.APPROACH: "0.55"}


def _square(ax: Any, pose: np.ndarray, size: float, **kw: Any) -> None:
    ax.add_patch(Polygon(square_corners(pose, size)[0], closed=True, **kw))


def _scene(ax: Any, scenario: Scenario) -> None:
    ws, size = scenario.workspace, scenario.box_spec.size
    ax.add_patch(Rectangle((0, 0), ws.width, ws.height, fill=False, lw=2, color="k"))
    for g in scenario.goals:
        _square(ax, g.pose, size, fill=False, ls="--", ec="tab:green", lw=1.2)
        ax.annotate(g.name, (g.x, g.y), fontsize=7, color="tab:green", ha="center",
                    va="center")
    for b in scenario.boxes:
        _square(ax, b.pose, size, fc="tab:blue", alpha=0.35, ec="tab:blue")
        ax.annotate(b.name, (b.x, b.y + 0.13), fontsize=7, color="tab:blue", ha="center")
    car = robot_corners(np.array(scenario.robot), scenario.car)[0]
    ax.add_patch(Polygon(car, closed=True, fill=False, ec="k", lw=1.2))


def _plan(ax: Any, scenario: Scenario, plan: Plan) -> None:
    for seg in plan.segments:
        p = seg.path
        if seg.pushing:
            ax.plot(p[:, 0], p[:, 1], color=_COLOURS[seg.kind], lw=2.2, solid_capstyle="round")
            if seg.box_path is not None:
                ax.plot(seg.box_path[:, 0], seg.box_path[:, 1], color=_COLOURS[seg.kind],
                        lw=0.8, ls=":")
        else:
            ax.plot(p[:, 0], p[:, 1], color=_COLOURS[seg.kind], lw=0.9)
    for pose in plan.final_box_poses:
        _square(ax, pose, scenario.box_spec.size, fill=False, ec="tab:red", lw=1.2)


def _legend(ax: Any, extra: tuple[Any, ...] = ()) -> None:
    handles = [plt.Line2D([], [], color=c, lw=2 if k is not SegmentKind.APPROACH else 1,
                          label=k.value) for k, c in _COLOURS.items()]
    ax.legend(handles=[*handles, *extra], loc="upper center", bbox_to_anchor=(0.5, -0.06),
              ncol=4, fontsize=7, frameon=False)


def plot_plan(scenario: Scenario, plan: Plan | None, out: str | Path | None = None,
              title: str | None = None, ax: Any = None) -> Any:
    """Draw ``scenario`` (and ``plan`` if given); save to ``out`` when given.

    Returns:
        The matplotlib Figure.
    """
    fig = ax.figure if ax is not None else plt.figure(figsize=(5.2, 6.4))
    ax = ax if ax is not None else fig.add_subplot(1, 1, 1)
    _scene(ax, scenario)
    if plan is not None:
        _plan(ax, scenario, plan)
    _legend(ax)
    ws = scenario.workspace
    ax.set_xlim(-0.1, ws.width + 0.1)
    ax.set_ylim(-0.1, ws.height + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title, fontsize=9)
    if out is not None:
        save_figure(fig, Path(out))
    return fig


def save_figure(fig: Any, path: Path) -> None:
    """Save ``fig`` to ``path`` atomically (:mod:`relopush_gym.files`) and close it."""
    try:
        with atomic_path(path, suffix=path.suffix) as tmp:
            fig.savefig(tmp, dpi=130, bbox_inches="tight")
    finally:
        plt.close(fig)


def plot_execution(scenario: Scenario, plan: Plan | None, trace: EpisodeTrace,
                   path: Path, note: str = "") -> None:
    """Write a png: the scenario and the last plan, then the executed paths on top.

    Args:
        scenario: The episode's scenario (start poses).
        plan: The last plan the expert followed, or None.
        trace: The executed episode (rear-axle path and box paths).
        path: Output png; written atomically.
        note: A second title line (e.g. which run drew it).
    """
    m = trace.metrics
    title = (f"success={m.success}  T_e={m.execution_time_s:.0f} s  "
             f"losses={m.n_contact_losses}  re-plans={m.n_replans}" + (f"\n{note}" if note else ""))
    fig = plot_plan(scenario, plan, title=title)
    ax = fig.axes[0]
    r = trace.robot_path
    (car_line,) = ax.plot(r[:, 0], r[:, 1], color="0.15", lw=0.8, ls="--",
                          label="rear axle (executed)")
    box_line = None
    for i in range(trace.box_paths.shape[1]):
        b = trace.box_paths[:, i]
        (box_line,) = ax.plot(b[:, 0], b[:, 1], color="tab:orange", lw=1.0,
                              label="boxes (executed)")
    for pose in trace.box_paths[-1]:
        _square(ax, pose, scenario.box_spec.size, fc="tab:orange", ec="k")
    _legend(ax, (car_line,) if box_line is None else (car_line, box_line))
    save_figure(fig, path)
