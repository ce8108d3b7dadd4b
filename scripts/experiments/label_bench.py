"""What DAgger's expert labels cost: plans per second and labels per plan, cached or not.

Run ``python -m scripts.experiments.label_bench --policy out/bc/bc_ReloPush-m3-v0.zip --env
ReloPush-m3-v0 [--episodes 3] [--steps 300] [--beta 0.0]``. A learned policy drives (with
the expert's action executed with probability ``--beta``) and every visited state is
labelled twice: by the caching :class:`~agents.imitation.labeller.ExpertLabeller`, and,
every ``--uncached-every`` steps, by planning from scratch at that state (what a labeller
without a cache would pay per label). Prints the machine line and one Markdown table.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of the benchmark."""
    parser.add_argument("--policy", required=True, help="learner policy zip")
    parser.add_argument("--env", default="ReloPush-m3-v0")
    parser.add_argument("--env-kwargs", default="{}", help="gym.make kwargs as JSON")
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--steps", type=int, default=300, help="steps per episode")
    parser.add_argument("--beta", type=float, default=0.0)
    parser.add_argument("--uncached-every", type=int, default=25,
                        help="plan from scratch at every n-th state")


def main(args: argparse.Namespace) -> int:
    """Run the benchmark and print the table."""
    import json

    import torch

    import relopush_gym  # noqa: F401
    from agents.datasets.recorder import RecordEpisode
    from agents.expert import ExpertConfig, execution_planner
    from agents.imitation.dagger import labelled_rollout
    from agents.imitation.labeller import ExpertLabeller
    from agents.imitation.policy import load_policy
    from agents.runner.provenance import machine_line

    torch.set_num_threads(1)
    print(f"machine: {machine_line()}")
    policy = load_policy(args.policy)
    env = RecordEpisode(gym.make(args.env, **json.loads(args.env_kwargs)))
    labeller, rng = ExpertLabeller(env), np.random.default_rng(0)
    planner = execution_planner("relopush", ExpertConfig())
    scratch, wall = [], time.perf_counter()
    for k in range(args.episodes):
        ro = labelled_rollout(env, labeller, policy, args.beta, 10_000 + k, args.steps, rng)
        base = env.unwrapped.scenario  # type: ignore[attr-defined]
        for t in range(0, ro.recorder.n_steps, args.uncached_every):
            obs_robot, boxes = _world(ro.recorder.observations[t], base)
            start = time.perf_counter()
            planner.plan(base.with_state(obs_robot, boxes), time_budget_s=10.0)
            scratch.append(time.perf_counter() - start)
        env = RecordEpisode(env.env)
    c = labeller.cost
    print(f"| env | labels | plans (cached) | plans/s | labels/plan | failed plans | "
          f"from-scratch plan [s] median (n) | wall [s] |\n|---|---|---|---|---|---|---|---|\n"
          f"| {args.env} | {c.labels} | {c.plans} | {c.plans_per_second:.1f} | "
          f"{c.labels_per_plan:.1f} | {c.failed_plans} | {np.median(scratch):.3f} "
          f"({len(scratch)}) | {time.perf_counter() - wall:.0f} |")
    return 0


def _world(obs: np.ndarray, scenario: object) -> tuple[np.ndarray, np.ndarray]:
    """Robot pose and box poses from a ``state`` observation (box yaw from its 4x angle)."""
    robot = np.array([obs[0], obs[1], np.arctan2(obs[3], obs[2])])
    b = np.asarray(obs[6:], dtype=np.float64).reshape(-1, 8)
    boxes = np.column_stack([b[:, 0], b[:, 1], np.arctan2(b[:, 3], b[:, 2]) / 4.0])
    return robot, boxes


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    add_arguments(parser)
    raise SystemExit(main(parser.parse_args()))
