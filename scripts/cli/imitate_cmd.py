"""``relopush imitate``: behaviour cloning or DAgger from Minari datasets, then evaluation.

Example::

    relopush imitate --algo bc --root data/minari --dataset relopush/m3/expert-v0 \
        --out out/bc --eval-episodes 100 --eval-instances m3

The policy is saved as ``OUT/<algo>_<env>.zip`` (an SB3 PPO zip: ``PPO.load`` reads it) with
a JSON of its training beside it; ``--eval-*`` runs it through the same episode harness as
the expert and writes one JSON line per episode to ``OUT/<algo>_<env>.eval.jsonl``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from relopush_gym.files import atomic_path
from scripts.cli.eval_cmd import resolve_instances
from scripts.cli.progress import Progress


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush imitate``."""
    parser.add_argument("--algo", choices=["bc", "dagger"], required=True)
    parser.add_argument("--dataset", action="append", required=True,
                        help="Minari dataset id (repeatable)")
    parser.add_argument("--root", default=os.environ.get("MINARI_DATASETS_PATH"),
                        help="Minari datasets root (default: $MINARI_DATASETS_PATH)")
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--epochs", type=int, default=30, help="BC epochs")
    parser.add_argument("--batch-size", type=int, default=512)
    parser.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate")
    parser.add_argument("--hidden", default="256,256,256", help="actor hidden widths")
    parser.add_argument("--features", choices=["ego", "ego-static", "flat"], default="ego",
                        help="car-relative features (ego-static: without speed and steering) "
                             "or the raw state vector")
    parser.add_argument("--all-episodes", action="store_true",
                        help="learn from failed episodes too")
    parser.add_argument("--max-episodes", type=int, default=None,
                        help="use only the first n episodes (learning curves)")
    parser.add_argument("--ensemble", type=int, default=1,
                        help="BC: train this many seeds and save the policy that averages "
                             "their actions (members kept under OUT/members/)")
    parser.add_argument("--init", default=None,
                        help="DAgger: start from this policy zip (skip the initial BC)")
    parser.add_argument("--rounds", type=int, default=4, help="DAgger rounds")
    parser.add_argument("--round-episodes", type=int, default=20, help="episodes per round")
    parser.add_argument("--round-epochs", type=int, default=8, help="epochs per round")
    parser.add_argument("--round-lr", type=float, default=None,
                        help="learning rate of the rounds (default: --lr / 3)")
    parser.add_argument("--beta0", type=float, default=0.5, help="DAgger beta of round 0")
    parser.add_argument("--beta-decay", type=float, default=0.5)
    parser.add_argument("--max-steps", type=int, default=1500, help="rollout step cap")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dagger-seed", type=int, default=200_000,
                        help="DAgger: rollout seeds start here (keep clear of --eval-seed)")
    parser.add_argument("--label-off-path", type=float, default=0.2,
                        help="DAgger: the labeller re-plans when the car is farther than this "
                             "from its plan [m]")
    parser.add_argument("--label-off-heading", type=float, default=0.6,
                        help="DAgger: ... or its heading is off by more [rad]")
    parser.add_argument("--mixing", choices=["step", "takeover"], default="step",
                        help="DAgger rollouts: per-step beta mixing with labeller labels, or "
                             "the expert taking over from the learner at a random step")
    parser.add_argument("--success-switches", type=int, default=1,
                        help="takeover: take-overs per seed the learner solved alone")
    parser.add_argument("--failure-switches", type=int, default=4,
                        help="takeover: take-overs per seed the learner failed")
    parser.add_argument("--takeover-noise", type=float, default=0.1,
                        help="takeover: DART sigma on the expert's executed actions")
    parser.add_argument("--takeover-burst-rate", type=float, default=0.02,
                        help="takeover: DART burst rate (bursts of 3-10 steps, scale 0.5)")
    parser.add_argument("--retrain", action="store_true",
                        help="DAgger: train a fresh policy on the aggregate every round "
                             "(--round-epochs, --round-lr) instead of training further")
    parser.add_argument("--eval-episodes", type=int, default=0, help="evaluation episodes")
    parser.add_argument("--eval-seed", type=int, default=0,
                        help="evaluation episode k resets with seed+k (Push1 docs: 100000)")
    parser.add_argument("--eval-env", default=None, help="evaluation env (default: data's)")
    parser.add_argument("--eval-instances", default=None, help="instance file or m2..m8")
    parser.add_argument("--eval-every-round", action="store_true",
                        help="DAgger: evaluate after every round (learning curve)")
    parser.add_argument("--eval-max-steps", type=int, default=None,
                        help="evaluation step cap (default: the env's registered limit)")
    parser.add_argument("--eval-workers", type=int, default=1)


def _spec(args: argparse.Namespace) -> Any:
    from agents.datasets.noise import NoiseConfig
    from agents.imitation.bc import BCConfig
    from agents.imitation.dagger import DAggerConfig
    from agents.imitation.pipeline import ImitateSpec
    from agents.imitation.takeover import TakeoverConfig

    hidden = tuple(int(h) for h in args.hidden.split(","))
    bc = BCConfig(epochs=args.epochs, batch_size=args.batch_size, learning_rate=args.lr,
                  hidden=hidden, features=args.features, seed=args.seed)
    round_bc = BCConfig(epochs=args.round_epochs, batch_size=args.batch_size,
                        learning_rate=args.round_lr or args.lr / 3, hidden=hidden,
                        features=args.features, seed=args.seed)
    dagger = DAggerConfig(rounds=args.rounds, episodes_per_round=args.round_episodes,
                          beta0=args.beta0, beta_decay=args.beta_decay,
                          max_steps=args.max_steps, seed=args.dagger_seed, bc=round_bc,
                          off_path=args.label_off_path, off_heading=args.label_off_heading,
                          mixing=args.mixing, retrain=args.retrain,
                          takeover=TakeoverConfig(args.success_switches, args.failure_switches,
                                                  NoiseConfig(args.takeover_noise,
                                                              args.takeover_burst_rate)))
    return ImitateSpec(root=str(args.root), dataset_ids=tuple(args.dataset), out=str(args.out),
                       bc=bc, dagger=dagger, successful_only=not args.all_episodes,
                       max_episodes=args.max_episodes, init=args.init,
                       ensemble=args.ensemble)


def evaluate(path: Path, args: argparse.Namespace, env_id: str, kwargs: dict[str, Any],
             tag: str = "") -> float:
    """Run the saved policy through the harness; writes JSONL, returns the success rate."""
    from agents.imitation.policy import LearnedEval, evaluate_learned

    kw = {k: v for k, v in kwargs.items() if k != "max_episode_steps"} if args.eval_env is None \
        else {}
    if args.eval_max_steps is not None:
        kw["max_episode_steps"] = args.eval_max_steps
    job = LearnedEval(str(path), args.eval_env or env_id, args.eval_episodes,
                      seed=args.eval_seed,
                      instances=resolve_instances(args.eval_instances),
                      env_kwargs=tuple(sorted(kw.items())), algo=args.algo)
    out = path.with_name(f"{path.stem}{tag}.eval.jsonl")
    ok = []
    with atomic_path(out) as tmp, open(tmp, "w", encoding="utf-8") as f:
        with Progress(job.n_episodes, f"eval {job.env_id}", unit="episode") as bar:
            for m in evaluate_learned(job, args.eval_workers):
                f.write(json.dumps(m.to_json()) + "\n")
                ok.append(m.success)
                bar.update({"success": m.success})
    rate = float(np.mean(ok))
    print(f"{path.name}{tag}: {sum(ok)}/{len(ok)} successful ({100 * rate:.1f} %) in "
          f"{job.env_id} -> {out}")
    return rate


def main(args: argparse.Namespace) -> int:
    """Run ``relopush imitate``."""
    import torch

    from agents.imitation.pipeline import env_of, run_bc, run_dagger, save_json

    if args.root is None:
        raise SystemExit("relopush imitate: give --root or set MINARI_DATASETS_PATH")
    if args.ensemble != 1 and args.algo != "bc":
        raise SystemExit(f"relopush imitate: --ensemble is for --algo bc, not {args.algo}")
    torch.set_num_threads(1)
    try:
        spec = _spec(args)
        env_id, kwargs = env_of(spec)
    except (FileNotFoundError, ValueError) as e:
        raise SystemExit(f"relopush imitate: {e}") from None
    curve: list[dict[str, Any]] = []

    def on_round(result: Any, path: Path) -> None:
        c = result.cost
        how = (f"learner success {result.rollout_success:.2f}, {len(result.rollouts)} "
               "take-overs stored" if args.mixing == "takeover" else
               f"beta {result.beta:.3f}, rollout success {result.rollout_success:.2f}")
        print(f"round {result.round}: {how}, {result.n_pairs} pairs, {c.plans} plans "
              f"({c.plans_per_second:.1f} plans/s, {c.labels_per_plan:.1f} labels/plan)")
        if args.eval_every_round and args.eval_episodes:
            rate = evaluate(path, args, env_id, kwargs, f".round{result.round}")
            curve.append({"round": result.round, "n_pairs": result.n_pairs, "success": rate})
            save_json(path.with_name(f"{path.stem}.curve.json"), {"curve": curve})

    if args.algo == "bc":
        with Progress(args.epochs * args.ensemble, "bc", unit="epoch") as bar:
            def on_epoch(_: int, history: Any) -> None:
                bar.update(val_mse=f"{history.val_loss[-1]:.4f}")
            path, info = run_bc(spec, on_epoch)
    else:
        path, info = run_dagger(spec, on_round)
    val = info["rounds"][-1]["val_loss"] if info.get("rounds") else info["bc_val_loss"][-1]
    print(f"saved {path} ({info['n_episodes']} demonstration episodes, {info['n_pairs']} pairs, "
          f"final validation MSE {val:.5f})")
    if args.eval_episodes:
        evaluate(path, args, env_id, kwargs)
    return 0
