"""Execution variants of a trained chunk policy (execution is a run-time choice, not trained).

    python -m scripts.experiments.chunk_execution resave IN.zip OUT.zip receding 1 0
    python -m scripts.experiments.chunk_execution eval IN.zip ReloPush-Push1-v0 60 1300000 \
        ensemble:1:0 receding:1:0 receding:4:0 ensemble:1:-0.5

``resave`` writes the same network with another execution (``EXECUTION EXEC_STEPS DECAY``),
so ``relopush eval --policy chunk:OUT.zip`` evaluates it; ``eval`` runs each variant
``EXECUTION:EXEC_STEPS:DECAY`` on episodes with seeds ``SEED ..`` through the harness and
prints its successes.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def _resave(args: argparse.Namespace) -> None:
    from agents.imitation.chunk import load_chunk, save_chunk, with_execution

    info = json.loads(Path(args.src).with_suffix(".json").read_text())
    info["execution_override"] = {"from": args.src, "execution": args.execution,
                                  "exec_steps": args.exec_steps, "ensemble_decay": args.decay}
    save_chunk(with_execution(load_chunk(args.src), args.execution, args.exec_steps,
                              args.decay), args.dst, info)


def _eval(args: argparse.Namespace) -> None:
    import gymnasium as gym
    import torch

    import relopush_gym  # noqa: F401  (registers the env ids)
    from agents.evaluation import run_episode
    from agents.imitation.chunk import StatefulChunk, load_chunk, with_execution

    torch.set_num_threads(1)
    base = load_chunk(args.src)
    for variant in args.variants:
        execution, steps, decay = variant.split(":")
        policy = with_execution(base, execution, int(steps), float(decay))
        ok = 0
        for k in range(args.episodes):
            env = gym.make(args.env)
            ok += run_episode(env, StatefulChunk(policy), args.seed + k).metrics.success
            env.close()
        print(f"{variant}: {ok}/{args.episodes} (seeds {args.seed}..)", flush=True)


def main() -> int:
    """Run ``resave`` or ``eval``."""
    parser = argparse.ArgumentParser(description=__doc__)
    sub = parser.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("resave")
    r.add_argument("src")
    r.add_argument("dst")
    r.add_argument("execution", choices=["ensemble", "receding"])
    r.add_argument("exec_steps", type=int)
    r.add_argument("decay", type=float)
    e = sub.add_parser("eval")
    e.add_argument("src")
    e.add_argument("env")
    e.add_argument("episodes", type=int)
    e.add_argument("seed", type=int)
    e.add_argument("variants", nargs="+")
    args = parser.parse_args()
    _resave(args) if args.cmd == "resave" else _eval(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
