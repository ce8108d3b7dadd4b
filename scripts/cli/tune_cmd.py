"""``relopush tune``: an Optuna study of PPO hyperparameters, resumable from its storage.

Example::

    relopush tune --env ReloPush-Reach-v0 --trials 20 --timesteps 100000 \
        --storage runs/tune_reach/study.db --out runs/tune_reach
    relopush tune ...                     # the same command again resumes the study

Each trial is a ``relopush train`` run under ``--out`` (``trial_NNN/run``) with its sampled
hyperparameters in ``trial_NNN/hyperparams.yml``; ``--out/summary.json`` holds the best
trial and every trial's state. See :mod:`agents.rl.tune` and docs/rl.md.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush tune``."""
    parser.add_argument("--env", required=True, help="registered env id")
    parser.add_argument("--trials", type=int, default=20, help="finished trials wanted")
    parser.add_argument("--timesteps", type=int, default=100_000, help="env steps per trial")
    parser.add_argument("--evaluations", type=int, default=5,
                        help="evaluations per trial (the pruner's checkpoints)")
    parser.add_argument("--eval-episodes", type=int, default=20, help="episodes per evaluation")
    parser.add_argument("--config", default=None, help="base zoo YAML (default: ppo.yml)")
    parser.add_argument("--env-kwargs", default="{}", help="JSON gym.make kwargs")
    parser.add_argument("--stop-below", type=float, default=0.0,
                        help="policy-side stop of every trial (see relopush train)")
    parser.add_argument("--seed", type=int, default=0, help="sampler and training seed")
    parser.add_argument("--startup-trials", type=int, default=5,
                        help="trials before the median pruner may prune")
    parser.add_argument("--storage", type=Path, required=True,
                        help="study storage: a .db file (SQLite) or a journal file")
    parser.add_argument("--study", default="relopush", help="study name in the storage")
    parser.add_argument("--out", type=Path, required=True, help="folder of the trials")


def main(args: argparse.Namespace) -> int:
    """Run or resume the study; print the best trial."""
    try:
        import optuna  # noqa: F401
    except ImportError:
        print("relopush tune: needs optuna (pip install -e '.[tune]')", file=sys.stderr)
        return 2
    from agents.rl.tune import TuneConfig, tune

    try:
        kwargs = json.loads(args.env_kwargs)
        if not isinstance(kwargs, dict):
            raise ValueError("--env-kwargs must be a JSON object")
        cfg = TuneConfig(env_id=args.env, out=str(args.out), storage=str(args.storage),
                         study_name=args.study, n_trials=args.trials, timesteps=args.timesteps,
                         n_evaluations=args.evaluations, eval_episodes=args.eval_episodes,
                         config=args.config, env_kwargs=kwargs, stop_below=args.stop_below,
                         seed=args.seed, n_startup_trials=args.startup_trials)
    except ValueError as e:
        print(f"relopush tune: {e}", file=sys.stderr)
        return 2
    args.storage.parent.mkdir(parents=True, exist_ok=True)
    summary = tune(cfg)
    best = summary["best"]
    print(f"{summary['n_trials']} trials ({summary['n_complete']} complete, "
          f"{summary['n_pruned']} pruned); best: "
          + ("none" if best is None else f"#{best['number']} {best['value']:.4f} "
             f"{json.dumps(best['params'])}"))
    return 0
