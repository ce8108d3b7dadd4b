"""``relopush train``: train PPO, SAC or TQC (optionally with HER) on a ReloPush id.

Example::

    relopush train --algo ppo --env ReloPush-Push1-v0 --timesteps 3000000 --seed 0 \
        --out runs/ppo_push1_s0
    relopush train --resume runs/ppo_push1_s0            # continue a stopped run
    tensorboard --logdir runs/ppo_push1_s0/tb

Hyperparameters come from the rl-zoo YAML of the algorithm (``agents/rl/hyperparams``) or
``--config FILE``. Every argument is checked before anything is built: a bad one prints one
line naming it and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

ALGOS = ("ppo", "sac", "tqc")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush train``."""
    parser.add_argument("--algo", choices=ALGOS, help="algorithm")
    parser.add_argument("--her", action="store_true",
                        help="HerReplayBuffer and the goal-dict observation (sac, tqc)")
    parser.add_argument("--env", help="registered env id, e.g. ReloPush-Push1-v0")
    parser.add_argument("--timesteps", type=int, default=None,
                        help="total env steps (default: the YAML entry's n_timesteps)")
    parser.add_argument("--config", default=None, help="rl-zoo format hyperparameter YAML")
    parser.add_argument("--seed", type=int, default=0, help="seed of torch, numpy and the envs")
    parser.add_argument("--n-envs", type=int, default=None, help="override the YAML n_envs")
    parser.add_argument("--vec", choices=("dummy", "subproc"), default="dummy",
                        help="VecEnv kind (dummy measured faster here)")
    parser.add_argument("--env-kwargs", default="{}", help="JSON gym.make kwargs")
    parser.add_argument("--eval-freq", type=int, default=20_000,
                        help="env steps between evaluations (0: none)")
    parser.add_argument("--eval-episodes", type=int, default=20, help="episodes per evaluation")
    parser.add_argument("--checkpoint-freq", type=int, default=50_000,
                        help="env steps between checkpoints")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--label", default="", help="method name in relopush compare "
                        "(default: the algo, +her); runs with one label are seeds of one row")
    parser.add_argument("--init", type=Path, default=None,
                        help="start PPO from this saved policy (a bc:/dagger: zip or a PPO model)")
    parser.add_argument("--critic-warmup", type=int, default=0,
                        help="with --init: env steps during which only the critic learns")
    parser.add_argument("--out", type=Path, default=None, help="run directory")
    parser.add_argument("--curriculum", default=None,
                        help="'default' (Reach -> Push1 -> Push2 -> m2 -> m3) or a JSON stage "
                             "file; --env names the hyperparameter entry; see docs/rl.md")
    parser.add_argument("--resume", type=Path, default=None,
                        help="continue the run in this directory (other arguments but "
                             "--timesteps are taken from its run.json)")


def _fail(message: str) -> int:
    print(f"relopush train: {message}", file=sys.stderr)
    return 2


def _env_kwargs(text: str) -> dict[str, Any]:
    value = json.loads(text)
    if not isinstance(value, dict):
        raise ValueError("--env-kwargs must be a JSON object")
    return value


def _check_env(env_id: str, kwargs: dict[str, Any]) -> None:
    import gymnasium as gym

    import relopush_gym  # noqa: F401

    if env_id not in gym.registry:
        known = ", ".join(k for k in gym.registry if k.startswith("ReloPush"))
        raise ValueError(f"--env {env_id!r} is not registered (known: {known})")


def _config(args: argparse.Namespace) -> Any:
    from agents.rl.hyperparams import load_hyperparams
    from agents.rl.train import TrainConfig, resolve

    if args.algo is None or args.env is None or args.out is None:
        raise ValueError("--algo, --env and --out are required (or --resume DIR)")
    kwargs = _env_kwargs(args.env_kwargs)
    _check_env(args.env, kwargs)
    cfg = TrainConfig(algo=args.algo, env_id=args.env, out=str(args.out),
                      timesteps=args.timesteps, her=args.her, seed=args.seed,
                      config=args.config, n_envs=args.n_envs, vec=args.vec, env_kwargs=kwargs,
                      eval_freq=args.eval_freq, eval_episodes=args.eval_episodes,
                      checkpoint_freq=args.checkpoint_freq, threads=args.threads,
                      progress_bar=not args.no_progress, label=args.label,
                      init=None if args.init is None else str(args.init),
                      critic_warmup=args.critic_warmup)
    if args.init is not None and not args.init.is_file():
        raise ValueError(f"--init {args.init}: no such model file")
    load_hyperparams(cfg.algo, cfg.env_id, cfg.config)
    hp = resolve(cfg)
    import gymnasium as gym

    gym.make(cfg.env_id, **hp.env_kwargs).close()  # bad env kwargs fail here, before training
    if (args.out / "run.json").exists():
        raise ValueError(f"--out {args.out} already holds a run (use --resume {args.out})")
    return cfg


def _curriculum(args: argparse.Namespace) -> int:
    from agents.rl.curriculum import DEFAULT_STAGES, Stage, load_stages, train_curriculum

    stages: tuple[Stage, ...]
    if args.curriculum == "default":
        stages, threshold, window = DEFAULT_STAGES, 0.8, 100
    else:
        stages, threshold, window = load_stages(args.curriculum)
    for stage in stages:
        _check_env(stage.env_id, stage.env_kwargs)
    cfg = _config(args)
    report = train_curriculum(cfg, stages, threshold, window)
    for r in report["results"]:
        print(f"stage {r['stage']} {r['env_id']}: steps {r['start']}..{r['end']}, "
              f"{'promoted' if r['promoted'] else 'not promoted (curriculum stops)'}")
    return 0


def main(args: argparse.Namespace) -> int:
    """Validate, train (or resume), print where the policy went."""
    from agents.rl.train import resume, train

    start = time.perf_counter()
    try:
        if args.resume is not None:
            if not (args.resume / "run.json").is_file():
                return _fail(f"--resume {args.resume}: no run.json there")
            if args.timesteps is not None and args.timesteps < 1:
                return _fail(f"--timesteps must be >= 1, got {args.timesteps}")
            result = resume(args.resume, args.timesteps)
        elif args.curriculum is not None:
            return _curriculum(args)
        else:
            cfg = _config(args)
            result = train(cfg)
    except (ValueError, FileNotFoundError, FileExistsError) as e:
        return _fail(str(e).splitlines()[0])
    print(f"trained {result.num_timesteps} env steps in {result.wall_s:.0f} s of training "
          f"({time.perf_counter() - start:.0f} s this session); policy: {result.model_path}")
    return 0
