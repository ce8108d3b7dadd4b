"""``relopush compare``: one results page from training runs and evaluation records.

Example::

    relopush compare runs/ppo_push1_s* runs/expert_push1.jsonl --out docs/results_agents.md

Each argument is a run directory of ``relopush train`` (its ``eval.jsonl`` from
``relopush eval --policy ppo:RUN/best.zip --out RUN/eval.jsonl`` gives the table row, its
``learning.jsonl`` the curve) or a JSONL file of ``relopush eval`` records (the expert).
One section per env id, in the order the arguments first name them, with one table per
training origin (expert and baselines, RL from scratch, imitation, RL fine-tuned from
imitation). The page and its PNGs (``<out stem>/<env id>.png``) are generated: never edit
them by hand.

``--keep-records docs/records`` first copies each source's small records there
(:mod:`agents.rl.records`) and builds the page from the copies, so that the page's own
command (``relopush compare docs/records/... --out ...``) regenerates it without ``runs/``.
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import sys
from collections import defaultdict
from pathlib import Path

from agents.rl.results import MethodRow, Source, load_source, method_rows
from relopush_gym.files import write_text

HEADER = ("| method | seeds | episodes | success % | time to solve (s) | contact losses / ep "
          "| return | final box error (m) | training steps | training wall (h) |\n"
          "|---|---|---|---|---|---|---|---|---|---|")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush compare``."""
    parser.add_argument("runs", nargs="+", type=Path,
                        help="run directories and/or JSONL files of eval records")
    parser.add_argument("--out", type=Path, required=True, help="Markdown page to write")
    parser.add_argument("--title", default="Agents against the ReloPush expert",
                        help="page title")
    parser.add_argument("--keep-records", type=Path, default=None,
                        help="copy each source's records into this folder (e.g. docs/records) "
                             "and build the page from the copies")


def _pm(pair: tuple[float, float], fmt: str, scale: float = 1.0, seeds: int = 1) -> str:
    if math.isnan(pair[0]):
        return "-"
    mean = f"{pair[0] * scale:{fmt}}"
    return mean if seeds < 2 else f"{mean} +- {pair[1] * scale:{fmt}}"


def _row(r: MethodRow) -> str:
    steps = f"{r.train_steps:,.0f}" if r.train_steps else "-"
    wall = f"{r.train_wall_s / 3600:.2f}" if r.train_wall_s else "-"
    return (f"| {r.label} | {r.n_seeds} | {r.n_episodes} | {_pm(r.success, '.1f', 100, r.n_seeds)}"
            f" | {_pm(r.time_to_solve_s, '.1f', seeds=r.n_seeds)}"
            f" | {_pm(r.contact_losses, '.2f', seeds=r.n_seeds)}"
            f" | {_pm(r.episode_return, '.1f', seeds=r.n_seeds)}"
            f" | {_pm(r.final_box_error_m, '.3f', seeds=r.n_seeds)} | {steps} | {wall} |")


#: Table sections of each scenario, by training origin, in page order.
SECTIONS = (("reference", "Expert and baselines"), ("scratch", "RL from scratch"),
            ("demonstrations", "Imitation (from demonstrations)"),
            ("bc-finetune", "RL fine-tuned from imitation"), ("finetune", "RL fine-tuned"))


def _sections(rows: list[MethodRow]) -> list[str]:
    """One table per training origin present in ``rows``."""
    out: list[str] = []
    for origin, title in SECTIONS:
        part = [r for r in rows if r.origin == origin]
        if part:
            out += [f"### {title}", "", HEADER] + [_row(r) for r in part] + [""]
    return out


def plot_curves(env_id: str, sources: list[Source], expert: float | None, path: Path) -> None:
    """Success rate against env steps and against wall-clock, the expert as a line."""
    import matplotlib.pyplot as plt

    from scripts.cli.plotting import save_figure

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    for s in sources:
        if s.curve is None:
            continue
        name = f"{s.label} ({Path(s.path).name})"
        axes[0].plot(s.curve.timesteps, s.curve.success, marker=".", label=name)
        axes[1].plot([w / 3600 for w in s.curve.wall_s], s.curve.success, marker=".", label=name)
    for ax, xlabel in zip(axes, ("env steps", "training wall-clock (h)"), strict=True):
        if expert is not None:
            ax.axhline(expert, color="k", linestyle="--", label="expert")
        ax.set_xlabel(xlabel)
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("evaluation success rate")
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(env_id)
    fig.tight_layout()
    save_figure(fig, path)


def _page(args: argparse.Namespace, sources: list[Source]) -> str:
    from scripts.cli.eval_cmd import machine

    rows = method_rows(sources)
    by_env: dict[str, list[MethodRow]] = defaultdict(list)
    for r in rows:
        by_env[r.env_id].append(r)
    envs = list(dict.fromkeys(s.env_id for s in sources))  # in the command's order
    figdir = args.out.with_suffix("")
    lines = [f"# {args.title}", "",
             "<!-- Generated by `relopush compare`; do not edit by hand. -->", "",
             f"Command: `relopush compare {' '.join(shlex.quote(str(p)) for p in args.runs)} "
             f"--out {args.out}`", "", f"Machine: {machine()}", "",
             "Success: the env's `is_success` at the end of the episode. Time to solve: "
             "simulated time of successful episodes. Contact losses: the harness's "
             "`n_contact_releases` (a box pushed for >= 0.5 s leaves the bumper away from its "
             "goal), the same definition for every policy. Final box error: the largest box "
             "position error at the end. Mean +- std over seeds where a method has several. "
             "Training steps and wall-clock: the run's last checkpoint. How the runs were "
             "made, their budgets and caveats: docs/rl.md.", ""]
    for env_id in envs:
        lines += [f"## {env_id}", ""] + _sections(by_env.get(env_id, []))
        curves = [s for s in sources if s.env_id == env_id and s.curve is not None]
        if curves:
            expert = next((r.success[0] for r in by_env.get(env_id, [])
                           if r.label == "expert"), None)
            png = figdir / f"{env_id}.png"
            plot_curves(env_id, curves, expert, png)
            rel = os.path.relpath(png, args.out.parent)
            lines += [f"![learning curves {env_id}]({rel})", ""]
    return "\n".join(lines)


def main(args: argparse.Namespace) -> int:
    """Read every source, write the page and its figures."""
    try:
        if args.keep_records is not None:
            from agents.rl.records import keep_records

            args.runs = [keep_records(p, args.keep_records) for p in args.runs]
            args.keep_records = None
        sources = [s for p in args.runs for s in load_source(p)]
    except (ValueError, OSError, KeyError) as e:
        print(f"relopush compare: {e}", file=sys.stderr)
        return 2
    args.out.parent.mkdir(parents=True, exist_ok=True)
    text = _page(args, sources)
    write_text(args.out, text + "\n")
    print(f"wrote {args.out} ({len(sources)} sources)")
    return 0
