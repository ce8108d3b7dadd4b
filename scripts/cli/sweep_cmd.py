"""``relopush sweep``: a training sweep, one SB3 run per hyperparameter point and seed.

Example::

    relopush sweep --grid '{"learning_rate": [3e-4, 1e-3]}' --seeds 0 1 2 \
        --base '{"env_id": "ReloPush-m3-v0", "total_timesteps": 200000}' \
        --out runs/sweep.jsonl --backend ray

Each trial calls ``agents.rl.train.train(**settings, seed=..., out_dir=...)`` (the RL
package's function) and its returned metrics become the trial's JSON line. ``--resume``
skips the finished trials; each trial has its own ``out_dir`` under ``--trials``.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from agents.runner import TaskUnavailable, run_jobs
from agents.runner.sweep import check_trainer, sweep_jobs
from scripts.cli import args as a
from scripts.cli.progress import Progress


def _json_object(text: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"not JSON ({e}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object, got {text!r}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush sweep``."""
    parser.add_argument("--grid", type=_json_object, required=True,
                        help='JSON object: hyperparameter -> list of values')
    parser.add_argument("--seeds", type=a.seed, nargs="+", default=[0])
    parser.add_argument("--base", type=_json_object, default={},
                        help="JSON object of settings shared by every trial")
    parser.add_argument("--trials", default="runs/sweep", help="folder for the trials' files")
    a.add_run_arguments(parser)


def check(args: argparse.Namespace) -> None:
    """Grid lists, the output, the workers, and that the trainer exists and takes them."""
    for key, values in args.grid.items():
        if not isinstance(values, list) or not values:
            raise a.UsageError(f"--grid {key!r} must map to a non-empty list, got {values!r}")
    a.check_run_arguments(args)
    try:
        check_trainer({**args.base, **args.grid})
    except (TaskUnavailable, ValueError) as e:
        raise a.UsageError(str(e)) from None


def main(args: argparse.Namespace) -> int:
    """Run the trials; print one line per trial."""
    jobs = sweep_jobs(args.grid, args.seeds, args.base, args.trials)
    with Progress(len(jobs), "sweep", "trial") as bar:
        s = run_jobs(jobs, args.out, args.backend, args.workers, args.resume, args.force,
                     on_record=bar.update)
    for r in s.records:
        point = {k: r["settings"][k] for k in args.grid}
        metrics = {k: v for k, v in r.items() if isinstance(v, int | float)
                   and k not in ("index", "seed", "job_wall_time_s")}
        print(f"{point} seed {r['seed']}: {metrics}")
    print(f"wrote {len(s.records)} trials to {s.out} ({s.n_resumed} resumed)")
    return 0
