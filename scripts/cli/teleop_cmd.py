"""``relopush teleop``: drive the car yourself and record the episodes as a Minari dataset.

Example::

    relopush teleop --env ReloPush-m3-v0 --out data/minari --dataset-id relopush/m3/human-v0

Arrow keys or WASD drive, space stops, Enter ends an episode, Escape quits; a joystick's
left stick works too. Episodes are stored as they finish (``source`` = ``human``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush teleop``."""
    parser.add_argument("--env", default="ReloPush-m3-v0", help="registered env id")
    parser.add_argument("--out", type=Path, required=True, help="Minari datasets root")
    parser.add_argument("--dataset-id", required=True, help="e.g. relopush/m3/human-v0")
    parser.add_argument("--episodes", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=9000)
    parser.add_argument("--env-kwargs", default="{}", help="extra gym.make kwargs as JSON")
    parser.add_argument("--operator", default="human", help="who drove (stored per episode)")


def main(args: argparse.Namespace) -> int:
    """Run ``relopush teleop``."""
    from agents.datasets.shards import merge_shards
    from agents.datasets.teleop import record_teleop

    layout = record_teleop(args.env, str(args.out), args.dataset_id, args.episodes, args.seed,
                           json.loads(args.env_kwargs), max_steps=args.max_steps,
                           operator=args.operator,
                           on_episode=lambda md: print(f"episode {md['episode_index']}: "
                                                       f"success {md['success']}"))
    if not layout.finished():
        print("no episode recorded")
        return 1
    from agents.datasets.metadata import dataset_metadata

    ds = merge_shards(layout, dataset_metadata("human", f"human teleoperation in {args.env}"))
    print(f"{args.dataset_id}: {ds.total_episodes} episodes, {ds.total_steps} steps under "
          f"{args.out}")
    return 0
