"""``relopush eval``: run a policy over many episodes and print a Table III style summary.

Example::

    relopush eval --policy expert --env ReloPush-m3-v0 --instances m3 --workers 2 \
        --out out/eval_m3.jsonl

With ``--instances``, episode k plays line k of the file (``m2`` .. ``m8`` name the bundled
paper files). One JSON line per episode is written to ``--out`` (a ``.part`` file that is
renamed when the run completes).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from pathlib import Path

from tqdm import tqdm

from agents.evaluation import Disturbance, EpisodeMetrics, EvalSpec, evaluate
from agents.expert import expert_config
from agents.summary import EvalSummary, summarize
from planners import PLANNER_NAMES


def add_expert_arguments(parser: argparse.ArgumentParser) -> None:
    """The planner and expert settings shared by ``relopush run`` and ``relopush eval``."""
    parser.add_argument("--planner", default="relopush", choices=PLANNER_NAMES,
                        help="planner the expert uses")
    parser.add_argument("--time-budget", type=float, default=10.0,
                        help="planning budget per plan call [s]")
    parser.add_argument("--margin", type=float, default=0.03,
                        help="planner obstacle inflation for execution [m]")
    parser.add_argument("--cruise-speed", type=float, default=None,
                        help="one cruise speed [m/s] for pushing, driving and reversing "
                             "(e.g. 0.36, the original's speed_limit); default 0.4/0.6/0.45")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush eval``."""
    parser.add_argument("--policy", default="expert",
                        help="policy spec: expert, random, ppo:PATH.zip, sac:PATH.zip, "
                             "tqc:PATH.zip (see agents/policies.py)")
    parser.add_argument("--env", default="ReloPush-m3-v0", help="registered env id")
    parser.add_argument("--episodes", type=int, default=None,
                        help="episodes (default: every instance line, or 10)")
    parser.add_argument("--instances", default=None,
                        help="instance file or m2..m8 for the bundled paper files")
    parser.add_argument("--seed", type=int, default=0, help="episode k resets with seed+k")
    parser.add_argument("--workers", type=int, default=1, help="worker processes")
    add_expert_arguments(parser)
    parser.add_argument("--max-replans", type=int, default=8, help="re-plans per episode")
    parser.add_argument("--open-loop", action="store_true",
                        help="run the first plan without re-planning (as the paper's robot)")
    parser.add_argument("--disturb", action="store_true",
                        help="knock the first pushed box off the bumper halfway (robustness)")
    parser.add_argument("--out", type=Path, required=True, help="results JSONL path")


def resolve_instances(name: str | None) -> str | None:
    """A path for an instance file argument; ``m2`` .. ``m8`` mean the bundled paper files."""
    if name is None:
        return None
    from relopush_gym.instances import PAPER_FILES, paper_instance_path

    if name in PAPER_FILES:
        return str(paper_instance_path(name))
    if not Path(name).is_file():
        raise SystemExit(f"relopush: instance file not found: {name}")
    return name


def _n_episodes(args: argparse.Namespace, instances: str | None) -> int:
    if args.episodes is not None:
        return int(args.episodes)
    if instances is None:
        return 10
    from relopush_gym.instances import load_instances

    return len(load_instances(instances))


def machine() -> str:
    """One line naming the machine: platform, CPU model, cores and load average."""
    model = "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            model = next(line.split(":", 1)[1].strip() for line in f
                         if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    return f"{platform.platform()}; {model}; {os.cpu_count()} cores; load average {load}"


def format_summary(s: EvalSummary, label: str) -> str:
    """The summary in the layout of the paper's Table III (mean (std))."""
    def cell(pair: tuple[float, float], fmt: str = ".2f") -> str:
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
        f"({100 * s.execution_success:.1f} %)",
        f"{'real-time factor':<26}{s.sim_time_s / max(s.wall_time_s, 1e-9):.1f}x "
        f"({s.sim_time_s:.0f} s simulated in {s.wall_time_s:.1f} s wall, planning included)",
    ]
    return "\n".join(rows)


def main(args: argparse.Namespace) -> int:
    """Run the evaluation, write the JSONL, print the summary."""
    from agents.policies import PolicySpecError, parse_policy

    try:
        parse_policy(args.policy)
    except PolicySpecError as e:
        raise SystemExit(f"relopush eval: --policy: {e}") from None
    instances = resolve_instances(args.instances)
    spec = EvalSpec(env_id=args.env, n_episodes=_n_episodes(args, instances), seed=args.seed,
                    policy=args.policy, instances=instances, planner=args.planner,
                    expert=expert_config(args.time_budget, args.max_replans, args.margin,
                                         args.cruise_speed, not args.open_loop),
                    disturbance=Disturbance() if args.disturb else None)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    part = args.out.with_name(args.out.name + ".part")
    results: list[EpisodeMetrics] = []
    with open(part, "w", encoding="utf-8") as f, tqdm(total=spec.n_episodes,
                                                       desc=args.env) as bar:
        for m in evaluate(spec, workers=args.workers):
            f.write(json.dumps(m.to_json()) + "\n")
            f.flush()
            results.append(m)
            bar.update(1)
            bar.set_postfix(ok=sum(r.success for r in results))
        os.fsync(f.fileno())
    os.replace(part, args.out)
    label = f"{args.policy}/{args.planner}" if args.policy == "expert" else args.policy
    print(format_summary(summarize(results), f"{args.env} ({label})"))
    print(f"machine: {machine()}")
    print(f"wrote {len(results)} episodes to {args.out}")
    return 0
