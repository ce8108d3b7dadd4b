"""``relopush imitate-chunk``: train a chunked policy (MLP or diffusion head), or take-over DAgger.

    relopush imitate-chunk --root data/minari --dataset relopush/push1/dart-v0 --out OUT \
        [--history 2 --horizon 8 --execution ensemble|receding --exec-steps 4] \
        [--head mlp|diffusion] [--features progress|ego] [--epochs 30]
    relopush imitate-chunk ... --takeover-rounds 3 --round-seeds 200 --rollout-seed 600000 \
        [--init OUT/chunk_ReloPush-m4-v0.zip] [--max-steps 3000]   (resumes by itself)

Evaluate with ``relopush eval --policy chunk:OUT/chunk_<env id>.zip``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

from scripts.cli.progress import Progress


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush imitate-chunk``."""
    parser.add_argument("--dataset", action="append", required=True, help="Minari id (repeat)")
    parser.add_argument("--root", default=os.environ.get("MINARI_DATASETS_PATH"),
                        help="Minari datasets root")
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--history", type=int, default=2, help="observation frames k")
    parser.add_argument("--horizon", type=int, default=8, help="actions per chunk H")
    parser.add_argument("--execution", choices=["ensemble", "receding"], default="ensemble")
    parser.add_argument("--exec-steps", type=int, default=4, help="receding: steps per chunk")
    parser.add_argument("--ensemble-decay", type=float, default=0.0,
                        help="temporal ensembling weight exp(m j) of a chunk's j-th action")
    parser.add_argument("--features", choices=["progress", "ego"], default="progress")
    parser.add_argument("--head", choices=["mlp", "diffusion"], default="mlp")
    parser.add_argument("--hidden", default="256,256,256", help="hidden widths")
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--batch-size", type=int, default=512)
    parser.add_argument("--lr", type=float, default=1e-3)
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    parser.add_argument("--max-episodes", type=int, default=None)
    parser.add_argument("--diffusion-steps", type=int, default=50)
    parser.add_argument("--inference-steps", type=int, default=8)
    parser.add_argument("--takeover-rounds", type=int, default=0,
                        help="take-over DAgger rounds (0: BC only)")
    parser.add_argument("--init", default=None, help="take-over: round-0 learner zip")
    parser.add_argument("--round-seeds", type=int, default=100, help="learner seeds per round")
    parser.add_argument("--rollout-seed", type=int, default=600_000)
    parser.add_argument("--max-steps", type=int, default=3000, help="take-over step cap")
    parser.add_argument("--instances", default=None, help="take-over: instance file")
    parser.add_argument("--failure-switches", type=int, default=4)
    parser.add_argument("--takeover-dataset", default=None,
                        help="Minari id of the take-overs (default <namespace>/chunk-takeover-v0)")


def _config(args: argparse.Namespace) -> Any:
    from agents.imitation.chunk_net import ChunkConfig

    return ChunkConfig(history=args.history, horizon=args.horizon, execution=args.execution,
                       exec_steps=args.exec_steps, ensemble_decay=args.ensemble_decay,
                       features=args.features, head=args.head,
                       hidden=tuple(int(h) for h in args.hidden.split(",")),
                       epochs=args.epochs, batch_size=args.batch_size,
                       learning_rate=args.lr, seed=args.seed,
                       diffusion_steps=args.diffusion_steps,
                       inference_steps=args.inference_steps)


def main(args: argparse.Namespace) -> int:
    """Run ``relopush imitate-chunk``."""
    import torch

    from agents.imitation.chunk_pipeline import (
        ChunkSpec,
        ChunkTakeoverSpec,
        run_chunk,
        run_chunk_takeover,
    )
    from agents.imitation.takeover import TakeoverConfig

    if args.root is None:
        raise SystemExit("relopush imitate-chunk: give --root or set MINARI_DATASETS_PATH")
    torch.set_num_threads(1)
    try:
        spec = ChunkSpec(str(args.root), tuple(args.dataset), str(args.out), _config(args),
                         args.max_episodes)
    except ValueError as e:
        raise SystemExit(f"relopush imitate-chunk: {e}") from None
    start = time.perf_counter()
    if args.takeover_rounds:
        head = args.dataset[0].rpartition("/")[0]
        tk = ChunkTakeoverSpec(spec, args.init, args.takeover_rounds, args.round_seeds,
                               args.rollout_seed, args.max_steps, args.instances,
                               TakeoverConfig(failure_switches=args.failure_switches),
                               args.takeover_dataset or f"{head}/chunk-takeover-v0")
        path = run_chunk_takeover(tk, lambda r: print(f"round {r['round']}: {r}", flush=True))
        print(f"saved {path} ({time.perf_counter() - start:.0f} s)")
        return 0
    with Progress(args.epochs, f"chunk-{args.head}", unit="epoch") as bar:
        path, info = run_chunk(spec, lambda _, h: bar.update(val=f"{h.val_loss[-1]:.4f}"))
    print(f"saved {path} ({info['n_episodes']} episodes, {info['n_pairs']} pairs, final "
          f"validation loss {info['val_loss'][-1]:.5f}, {time.perf_counter() - start:.0f} s)")
    return 0
