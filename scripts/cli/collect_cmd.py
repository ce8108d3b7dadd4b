"""``relopush collect``: record expert demonstrations as a Minari dataset.

Example::

    relopush collect --policy expert --env ReloPush-m3-v0 --episodes 100 --instances m3 \
        --workers 2 --out data/minari --dataset-id relopush/m3/expert-v0

``--out`` is a Minari datasets root: ``MINARI_DATASETS_PATH=data/minari`` makes
``minari.load_dataset("relopush/m3/expert-v0")`` read it. Episodes are stored one shard each
as they finish (crash-safe) and merged at the end; ``--resume`` continues an interrupted run.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import time
from pathlib import Path
from typing import Any

from scripts.cli import args as a
from scripts.cli.eval_cmd import add_expert_arguments, resolve_instances
from scripts.cli.progress import Progress


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush collect``."""
    parser.add_argument("--policy", choices=["expert"], default="expert",
                        help="who acts (the ReloPush expert)")
    parser.add_argument("--env", default="ReloPush-m3-v0", help="registered env id")
    parser.add_argument("--episodes", type=int, required=True, help="episodes to collect")
    parser.add_argument("--instances", default=None,
                        help="instance file or m2..m8 (episode k plays line k)")
    parser.add_argument("--seed", type=int, default=0, help="episode k resets with seed+k")
    parser.add_argument("--workers", type=int, default=1, help="worker processes")
    parser.add_argument("--obs-mode", default=None,
                        help="env obs_mode (state, goal, pixels, ...); default the env's")
    parser.add_argument("--env-kwargs", default="{}",
                        help='extra gym.make kwargs as JSON, e.g. \'{"n_boxes": 1}\'')
    parser.add_argument("--no-jpeg", action="store_true", help="store pixels losslessly")
    parser.add_argument("--action-noise", type=a.float_range(0.0), default=0.0,
                        help="DART: std of Gaussian noise on the executed action (normalised "
                             "units); stored actions stay the expert's clean labels")
    parser.add_argument("--burst-rate", type=a.float_range(0.0, 1.0), default=0.0,
                        help="DART: chance per step of a perturbation burst (constant offset)")
    parser.add_argument("--burst-steps", type=a.int_pair(1), default=(3, 10),
                        help="DART: burst length range in steps, LO,HI")
    parser.add_argument("--burst-scale", type=a.float_range(0.0), default=0.5,
                        help="DART: a burst's offset is uniform in +-this per component")
    add_expert_arguments(parser)
    parser.add_argument("--out", type=Path, required=True, help="Minari datasets root")
    parser.add_argument("--dataset-id", required=True,
                        help="Minari id, e.g. relopush/m3/expert-v0")
    parser.add_argument("--resume", action="store_true",
                        help="skip episodes already stored (continue an interrupted run)")


def _git_sha() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=5, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def _cpu_seconds() -> float:
    """User + system CPU time of this process and its finished children [s]."""
    total = 0.0
    for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN):
        r = resource.getrusage(who)
        total += r.ru_utime + r.ru_stime
    return total


def main(args: argparse.Namespace) -> int:
    """Run ``relopush collect``."""
    import gymnasium as gym

    from agents.datasets.collect import collect, merge

    try:
        kwargs = json.loads(args.env_kwargs)
    except json.JSONDecodeError as e:
        raise SystemExit(f"relopush collect: --env-kwargs is not JSON: {e}") from None
    if args.obs_mode is not None:
        kwargs["obs_mode"] = args.obs_mode
    try:
        spec = _spec(args, kwargs)
    except ValueError as e:
        raise SystemExit(f"relopush collect: {e}") from None
    start, cpu0, n_ok, n = time.perf_counter(), _cpu_seconds(), 0, 0
    try:
        records = collect(spec, workers=args.workers, resume=args.resume)
        with Progress(args.episodes, "collect", "episode") as bar:
            for record in records:
                n += 1
                n_ok += bool(record["success"])
                bar.update(record)
    except (FileExistsError, ValueError, gym.error.Error) as e:
        raise SystemExit(f"relopush collect: {e}") from None
    wall, cpu = time.perf_counter() - start, _cpu_seconds() - cpu0
    print(f"merging the shards into {spec.dataset_id} ...", flush=True)
    dataset = merge(spec)
    print(f"collected {n} episodes ({n_ok} successful) in {wall:.1f} s with "
          f"{args.workers} worker(s): {3600.0 * n / max(wall, 1e-9) / args.workers:.0f} "
          f"episodes/h/worker wall-clock, {3600.0 * n / max(cpu, 1e-9):.0f} episodes per "
          f"CPU-hour ({cpu:.1f} CPU-s)")
    print(f"{spec.dataset_id}: {dataset.total_episodes} episodes, {dataset.total_steps} steps "
          f"under {args.out}")
    return 0


def _spec(args: argparse.Namespace, kwargs: dict[str, Any]) -> Any:
    from agents.datasets.collect import CollectSpec
    from agents.datasets.noise import NoiseConfig
    from agents.expert import expert_config

    noise = NoiseConfig(sigma=args.action_noise, burst_rate=args.burst_rate,
                        burst_steps=args.burst_steps, burst_scale=args.burst_scale)
    return CollectSpec(
        env_id=args.env, n_episodes=args.episodes, dataset_id=args.dataset_id,
        root=str(args.out), seed=args.seed, instances=resolve_instances(args.instances),
        planner=args.planner, env_kwargs=tuple(sorted(kwargs.items())),
        expert=expert_config(args.time_budget, planner_margin=args.margin,
                             cruise_speed=args.cruise_speed),
        jpeg_encoding=not args.no_jpeg, code_permalink=_git_sha(), noise=noise)
