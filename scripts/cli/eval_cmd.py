"""``relopush eval``: run a policy over many episodes and print a Table III style summary.

Example::

    relopush eval --policy expert --env ReloPush-m3-v0 --instances m3 --workers 2 \
        --out out/eval_m3.jsonl

With ``--instances``, episode k plays line k of the file (``m2`` .. ``m8`` name the bundled
paper files). One JSON line per episode is written to ``--out`` (a ``.part`` file that is
renamed when the run completes); each episode is one job of the experiment runner
(``agents.runner``), so ``--resume``, ``--force``, ``--workers`` and ``--backend`` work as in
``relopush bench``.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from agents.evaluation import Disturbance, EpisodeMetrics, EvalSpec
from agents.expert import expert_config
from agents.runner import run_jobs
from agents.runner.builtin import episode_jobs
from agents.runner.provenance import machine_line
from agents.runner.summary import summarize as summarize_records
from agents.summary import EvalSummary, summarize_episodes
from planners import PLANNER_NAMES
from relopush_gym.envs.disturbance import NudgeConfig
from scripts.cli import args as a
from scripts.cli.progress import Progress


def add_expert_arguments(parser: argparse.ArgumentParser) -> None:
    """The planner and expert settings shared by ``relopush run`` and ``relopush eval``."""
    parser.add_argument("--planner", default="relopush", choices=PLANNER_NAMES,
                        help="planner the expert uses")
    parser.add_argument("--time-budget", type=a.positive, default=10.0,
                        help="planning budget per plan call [s]")
    parser.add_argument("--margin", type=a.float_range(0.0, 0.5), default=0.03,
                        help="planner obstacle inflation for execution [m]")
    parser.add_argument("--cruise-speed", type=a.cruise_speed, default=None,
                        help="one cruise speed [m/s] for pushing, driving and reversing "
                             "(e.g. 0.36, the original's speed_limit); default 0.4/0.6/0.45")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush eval``."""
    parser.add_argument("--policy", type=policy_spec, default="expert",
                        help="policy spec: expert, random, ppo:PATH.zip, sac:PATH.zip, "
                             "tqc:PATH.zip, bc:PATH.zip, dagger:PATH.zip "
                             "(see agents/policies.py)")
    parser.add_argument("--env", type=a.env_id, default="ReloPush-m3-v0",
                        help="registered env id")
    parser.add_argument("--episodes", type=a.count, default=None,
                        help="episodes (default: every instance line, or 10)")
    parser.add_argument("--instances", type=a.instances, default=None,
                        help="instance file or m2..m8 for the bundled paper files")
    parser.add_argument("--seed", type=a.seed, default=0, help="episode k resets with seed+k")
    add_expert_arguments(parser)
    parser.add_argument("--max-replans", type=a.int_range(0), default=8,
                        help="re-plans per episode")
    parser.add_argument("--open-loop", action="store_true",
                        help="run the first plan without re-planning (as the paper's robot)")
    parser.add_argument("--disturb", type=disturb_spec, nargs="?", const="knock", default=None,
                        help="robustness: 'knock' (the default: knock the first pushed box "
                             "off the bumper halfway) or 'nudge[:DMIN-DMAX[:TMIN-TMAX"
                             "[:AMIN-AMAX]]]' (nudge a random box DMIN-DMAX m, turned "
                             "AMIN-AMAX deg, every TMIN-TMAX s; default nudge:0.03-0.05:20-40)")
    parser.add_argument("--no-corrections", action="store_true",
                        help="re-plan without corrective pushes (the full planner only)")
    parser.add_argument("--no-slide-anticipation", action="store_true",
                        help="stop pushes at the planned end, not short of it by the slide")
    parser.add_argument("--env-kwargs", type=env_kwargs, default={},
                        help='extra gym.make kwargs as a JSON object, e.g. '
                             '\'{"randomization": "real_robot"}\'')
    a.add_run_arguments(parser)


def disturb_spec(text: str) -> str | NudgeConfig:
    """Parse ``--disturb``: ``knock``, or ``nudge[:DMIN-DMAX[:TMIN-TMAX[:AMIN-AMAX]]]``."""
    head, *parts = text.split(":")
    if head == "knock" and not parts:
        return "knock"
    if head != "nudge" or len(parts) > 3:
        raise argparse.ArgumentTypeError(f"--disturb {text!r}: expected knock or "
                                         "nudge[:DMIN-DMAX[:TMIN-TMAX[:AMIN-AMAX]]]")
    try:
        ranges = [tuple(float(v) for v in p.split("-")) for p in parts]
        if any(len(r) != 2 for r in ranges):
            raise ValueError("each range is LOW-HIGH")
        names = ("distance", "interval", "angle")
        kw: dict[str, Any] = dict(zip(names, ranges, strict=False))
        if "angle" in kw:
            kw["angle"] = tuple(math.radians(v) for v in kw["angle"])
        return NudgeConfig(**kw)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"--disturb {text!r}: {e}") from None


def policy_spec(text: str) -> str:
    """Parse ``--policy``: a spec that :func:`agents.policies.parse_policy` accepts."""
    from agents.policies import PolicySpecError, parse_policy

    try:
        parse_policy(text)
    except PolicySpecError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def env_kwargs(text: str) -> dict[str, Any]:
    """Parse ``--env-kwargs``: a JSON object of ``gym.make`` keyword arguments."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise argparse.ArgumentTypeError(f"not JSON ({e}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object, got {text!r}")
    return value


def check(args: argparse.Namespace) -> None:
    """Output, workers, enough instance lines for ``--episodes``, and an env that builds."""
    a.check_run_arguments(args)
    if args.instances is not None and args.episodes is not None \
            and args.episodes > args.instances.n_lines:
        raise a.UsageError(f"--episodes {args.episodes} needs {args.episodes} lines; "
                           f"{args.instances.name} has {args.instances.n_lines}")
    import gymnasium as gym

    try:
        gym.make(args.env, **args.env_kwargs).close()
    except (gym.error.Error, ValueError, TypeError) as e:
        raise a.UsageError(f"--env-kwargs: {type(e).__name__}: {e}") from None


def resolve_instances(name: str | None) -> str | None:
    """A path for an instance file argument; ``m2`` .. ``m8`` mean the bundled paper files.

    Raises:
        UsageError: No such file (one line and exit 2, as for every bad argument).
    """
    if name is None:
        return None
    from relopush_gym.tasks.instances import resolve_instance_file

    try:
        return str(resolve_instance_file(name))
    except (OSError, ValueError) as e:
        raise a.UsageError(str(e)) from None


def _n_episodes(args: argparse.Namespace, instances: Any) -> int:
    if args.episodes is not None:
        return int(args.episodes)
    return 10 if instances is None else int(instances.n_lines)


def machine() -> str:
    """One line naming the machine: platform, CPU model, cores and load average."""
    return machine_line()


def format_summary(s: EvalSummary, label: str) -> str:
    """The summary in the layout of the paper's Table III (mean (std))."""
    def cell(pair: tuple[float, float], fmt: str = ".2f") -> str:
        if math.isnan(pair[0]):
            return "-"
        return f"{pair[0]:{fmt}} ({pair[1]:{fmt}})"

    rows = [
        f"{'Scenario':<26}{label}",
        f"{'N_loss':<26}{cell(s.contact_losses)}",
        f"{'T_e (s)':<26}{cell(s.execution_time_s, '.1f')}",
        f"{'re-plans':<26}{cell(s.replans)}",
        f"{'driven length (m)':<26}{cell(s.driven_length_m)}",
        f"{'planning time (s)':<26}{cell(s.planning_time_s, '.3f')}",
        f"{'planner solved':<26}{s.n_planner_solved}/{s.n_episodes}",
        f"{'execution success':<26}{s.n_success}/{s.n_planner_solved} of solved "
        f"({'-' if math.isnan(s.execution_success) else f'{100 * s.execution_success:.1f}'}"
        " %)",
        f"{'final box error':<26}{s.final_position_m[0]:.4f} / {s.final_position_m[1]:.4f} / "
        f"{s.final_position_m[2]:.4f} m, {s.final_yaw_deg[0]:.2f} / {s.final_yaw_deg[1]:.2f} / "
        f"{s.final_yaw_deg[2]:.2f} deg (median / p90 / max)",
        f"{'real-time factor':<26}{s.sim_time_s / max(s.wall_time_s, 1e-9):.1f}x "
        f"({s.sim_time_s:.0f} s simulated in {s.wall_time_s:.1f} s wall, planning included)",
    ]
    return "\n".join(rows)


def _metrics(rec: dict[str, Any]) -> EpisodeMetrics:
    fields = EpisodeMetrics.__dataclass_fields__
    kwargs: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v
                              for k, v in rec.items() if k in fields}
    return EpisodeMetrics(**kwargs)


def format_details(records: list[dict[str, Any]]) -> str:
    """S %, T_e median / p95 / max over successes, and the failures by reason."""
    g = summarize_records(records, ("env_id",), {"T_e": ("execution_time_s", 1.0)})[0]
    t = g.stats["T_e"]
    return (f"{'S %':<26}{g.success_pct:.1f}\n"
            f"{'T_e (s) median/p95/max':<26}{t.value('median')} / {t.value('p95')} / "
            f"{t.value('max')}\n{'failures':<26}{g.failures_text()}")


def main(args: argparse.Namespace) -> int:
    """Run the evaluation on the runner (JSONL to --out), print the summary."""
    instances = args.instances
    spec = EvalSpec(env_id=args.env, n_episodes=_n_episodes(args, instances), seed=args.seed,
                    policy=args.policy,
                    instances=None if instances is None else instances.path,
                    planner=args.planner,
                    expert=expert_config(args.time_budget, args.max_replans, args.margin,
                                         args.cruise_speed, not args.open_loop,
                                         corrections=not args.no_corrections,
                                         anticipate_slide=False if args.no_slide_anticipation
                                         else None),
                    disturbance=Disturbance() if args.disturb == "knock" else None,
                    nudge=args.disturb if isinstance(args.disturb, NudgeConfig) else None,
                    env_kwargs=tuple(sorted(args.env_kwargs.items())))
    jobs = episode_jobs(spec, instances)
    with Progress(len(jobs), args.env, "episode") as bar:
        run = run_jobs(jobs, args.out, args.backend, args.workers, args.resume, args.force,
                       on_record=bar.update)
    results = [_metrics(r) for r in run.records]
    label = f"{args.policy}/{args.planner}" if args.policy == "expert" else args.policy
    print(format_summary(summarize_episodes(results), f"{args.env} ({label})"))
    print(format_details(run.records))
    print(f"machine: {machine()}")
    print(f"wrote {len(results)} episodes to {run.out} ({run.n_resumed} resumed)")
    return 0
