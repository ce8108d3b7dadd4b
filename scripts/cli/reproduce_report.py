"""The page ``relopush reproduce`` writes: Tables I-III beside the paper's, figures, notes."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from agents.runner.provenance import machine_line
from agents.runner.summary import Group, Stat, summarize
from relopush_gym.files import write_text
from scripts.cli import paper_values as pv
from scripts.cli.reproduce_notes import header, notes
from scripts.cli.reproduce_run import Run

LABELS = {"relopush": "ReloPush", "npr": "NPR", "mp": "MP"}


PLAN_METRICS = {"T_p": ("planning_time_s", 1e3), "L_t": ("total_length_m", 1.0),
                "L_p": ("push_length_m", 1.0), "N_pre": ("n_prerelocations", 1.0),
                "N_obs": ("n_blocker_removals", 1.0)}
EPISODE_METRICS = {"T_e": ("execution_time_s", 1.0), "N_loss": ("n_contact_losses", 1.0),
                   "replans": ("n_replans", 1.0), "T_p": ("planning_time_s", 1.0),
                   "driven": ("driven_length_m", 1.0)}


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def _by_key(groups: list[Group]) -> dict[tuple[str, ...], Group]:
    return {g.key: g for g in groups}


def _plan_groups(run: Run) -> Iterator[tuple[str, str, Group]]:
    """``(scenario, planner, group)`` of the bench records, in the paper's table order."""
    g = _by_key(summarize(run.bench_records(), ("instance_file", "planner"), PLAN_METRICS))
    for f in pv.SCENARIOS:
        for p in pv.PLANNERS:
            if (f, p) in g:
                yield f, p, g[(f, p)]


def table_1(run: Run) -> list[str]:
    """Table I: S %, T_p and L_t, ours beside the paper's."""
    rows = []
    for f, p, x in _plan_groups(run):
        t = x.stats["T_p"]
        rows.append([f, LABELS[p], str(x.n), f"{x.success_pct:.0f}", pv.paper_success(f, p),
                     t.cell(1), t.value("median", 0), t.value("p95", 0), t.value("max", 0),
                     pv.paper_cell(pv.T_P_MS, f, p), x.stats["L_t"].cell(1),
                     pv.paper_cell(pv.L_T_M, f, p), x.failures_text()])
    return _table(["scenario", "planner", "n", "S % ours", "S % paper", "T_p ms ours",
                   "median", "p95", "max", "T_p ms paper", "L_t m ours", "L_t m paper",
                   "failures (ours)"], rows)


def table_2(run: Run) -> list[str]:
    """Table II: N_pre, N_obs and L_p, ours beside the paper's."""
    rows = []
    for f, p, x in _plan_groups(run):
        s = x.stats
        rows.append([f, LABELS[p], s["N_pre"].cell(2), pv.paper_cell(pv.N_PRE, f, p, 2),
                     s["N_obs"].cell(2), pv.paper_cell(pv.N_OBS, f, p, 2),
                     s["L_p"].cell(1), pv.paper_cell(pv.L_P_M, f, p)])
    return _table(["scenario", "planner", "N_pre ours", "N_pre paper", "N_obs ours",
                   "N_obs paper", "L_p m ours", "L_p m paper"], rows)


def _episode_groups(records: list[dict[str, Any]], by: tuple[str, ...]) -> list[Group]:
    return summarize(records, by, EPISODE_METRICS)


def table_3(run: Run) -> list[str]:
    """Table III: simulated open-loop execution beside the paper's real-robot trials."""
    recs = [{**r, "file": r["instance"]["file"]} for r in run.records("table3")]
    g = _by_key(_episode_groups(recs, ("file", "planner")))
    rows = []
    for f in pv.SCENARIOS:
        for p in pv.PLANNERS:
            x = g.get((f, p))
            lines = "-" if x is None else ", ".join(
                str(r["index"]) for r in recs if r["file"] == f and r["planner"] == p)
            rows.append([f, LABELS[p], lines, "-" if x is None else f"{x.success_pct:.0f}",
                         "-" if x is None else _loss_all(recs, f, p),
                         pv.paper_cell(pv.N_LOSS, f, p, 2),
                         "-" if x is None else x.stats["T_e"].cell(1),
                         pv.paper_cell(pv.T_E_S, f, p),
                         "-" if x is None else x.failures_text()])
    return _table(["scenario", "planner", "lines", "S % (sim)", "N_loss sim", "N_loss paper",
                   "T_e s sim", "T_e s paper (real)", "failures (sim)"], rows)


def _loss_all(recs: list[dict[str, Any]], f: str, p: str) -> str:
    return Stat.of(r["n_contact_losses"] for r in recs
                   if r["file"] == f and r["planner"] == p and r["planner_solved"]).cell(2)


def expert_table(run: Run) -> list[str]:
    """Closed-loop expert on paper instances: solved, executed, N_loss, T_e, re-plans."""
    recs = [{**r, "file": r["instance"]["file"]} for r in run.records("expert")]
    return _execution_rows(recs, "file")


def random_table(run: Run) -> list[str]:
    """The expert on random layouts, per box count."""
    recs = [{**r, "boxes": dict(r["settings"]["env_kwargs"])["n_boxes"]}
            for r in run.records("random")]
    return _execution_rows(recs, "boxes")


def _execution_rows(recs: list[dict[str, Any]], by: str) -> list[str]:
    rows = []
    for x in _episode_groups(recs, (by,)):
        mine = [r for r in recs if str(r[by]) == x.key[0]]
        solved = sum(r["planner_solved"] for r in mine)
        t = x.stats["T_e"]
        rows.append([x.key[0], str(x.n), str(solved), f"{x.n_success}/{solved}",
                     f"{x.success_pct:.0f}", _loss_solved(mine), x.stats["replans"].cell(2),
                     t.cell(1), t.value("median"), t.value("p95"), t.value("max"),
                     x.stats["T_p"].cell(2), x.failures_text()])
    return _table([by, "n", "planner solved", "executed (of solved)", "S %",
                   "N_loss (solved)", "re-plans", "T_e s", "median", "p95", "max",
                   "planning s", "failures"], rows)


def _loss_solved(recs: list[dict[str, Any]]) -> str:
    return Stat.of(r["n_contact_losses"] for r in recs if r["planner_solved"]).cell(2)


def _figure(page: Path, path: Path, caption: str) -> list[str]:
    rel = os.path.relpath(path, page.parent)
    return [f"![{caption}]({rel})", "", f"*{caption}.*", ""]


def write_page(run: Run, figures: dict[str, tuple[Path, str]], page: Path) -> None:
    """Write the results page atomically."""
    lines = header(run)
    sections = [("Table I: planning performance", table_1(run), ["fig4"]),
                ("Table II: planning behaviour", table_2(run), ["fig5_m6", "fig5_m4"]),
                ("Table III: execution (simulated, open loop) beside the real robot",
                 table_3(run), []),
                ("Expert execution (closed loop) on the paper instances", expert_table(run),
                 ["execution_m8"]),
                ("Random layouts (closed-loop expert)", random_table(run), [])]
    for title, table, figs in sections:
        lines += [f"## {title}", "", *table, ""]
        for name in figs:
            lines += _figure(page, *figures[name])
    lines += notes(run)
    lines += ["", f"Machine after the run: {machine_line(run.machine_after)}.", ""]
    write_text(page, "\n".join(lines))
