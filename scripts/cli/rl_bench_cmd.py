"""``relopush rl-bench``: RL throughput here (VecEnv kinds, torch threads, env share).

Example::

    relopush rl-bench --env ReloPush-Push1-v0 --env-kwargs '{"obs_mode": "ego"}'

Prints env steps/s of DummyVecEnv and SubprocVecEnv, and of PPO and SAC training with 1 and
2 torch threads, with the shares of training time spent in the env, in gradient updates
and in the rest (action inference, buffers). Record the results with
the machine line in docs/rl.md.
"""

from __future__ import annotations

import argparse
import json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush rl-bench``."""
    parser.add_argument("--env", default="ReloPush-Random-v0", help="registered env id")
    parser.add_argument("--env-kwargs", default='{"n_boxes": 1, "max_episode_steps": 600}',
                        help="JSON gym.make kwargs")
    parser.add_argument("--vec-steps", type=int, default=4000, help="env steps per VecEnv case")
    parser.add_argument("--ppo-steps", type=int, default=8192, help="PPO steps per case")
    parser.add_argument("--sac-steps", type=int, default=1000, help="SAC steps per case")
    parser.add_argument("--skip", default="", help="comma list of parts to skip: vec,train")


def main(args: argparse.Namespace) -> int:
    """Run the measurements and print one line each."""
    from scripts.cli.eval_cmd import machine
    from scripts.cli.rl_throughput import train_throughput, vec_throughput

    kw = json.loads(args.env_kwargs)
    skip = set(args.skip.split(","))
    print(f"machine: {machine()}")
    if "vec" not in skip:
        for vec in ("dummy", "subproc"):
            for n in (1, 2, 4):
                sps = vec_throughput(args.env, kw, vec, n, args.vec_steps)
                print(f"{vec:8s} n_envs={n}: {sps:7.0f} env steps/s", flush=True)
    if "train" not in skip:
        ppo = {"n_steps": 256, "batch_size": 256, "n_epochs": 10,
               "policy_kwargs": {"net_arch": {"pi": [256, 256], "vf": [256, 256]}}}
        sac = {"learning_starts": 500, "buffer_size": 20_000, "batch_size": 256,
               "policy_kwargs": {"net_arch": [256, 256]}}
        for threads in (1, 2):
            for algo, akw, n_envs, steps in (("ppo", ppo, 8, args.ppo_steps),
                                             ("sac", sac, 1, args.sac_steps)):
                r = train_throughput(algo, args.env, kw, akw, n_envs, steps, threads,
                                     {"norm_obs": True, "norm_reward": False})
                print(f"{algo} threads={threads} n_envs={n_envs}: {r.steps_per_s:6.0f} env "
                      f"steps/s over {r.steps} steps; env {100 * r.env_share:.0f} %, updates "
                      f"{100 * r.update_share:.0f} %, rest (inference, buffers) "
                      f"{100 * (1 - r.env_share - r.update_share):.0f} %",
                      flush=True)
    print(f"machine after: {machine()}")
    return 0
