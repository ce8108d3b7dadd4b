"""The ``relopush`` command: one subcommand per module in :mod:`scripts`.

Each subcommand module defines ``add_arguments(parser)`` and ``main(args) -> int``; it is
imported only when its subcommand runs, so ``relopush --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

#: subcommand -> (module under ``scripts``, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("run_cmd", "plan and execute one episode with the expert; print metrics, write media"),
    "plan": ("plan_cmd", "plan one paper instance and print its metrics"),
    "bench": ("bench_cmd", "benchmark planners on instance files (Tables I and II)"),
    "eval": ("eval_cmd", "evaluate a policy in the env over many episodes (Table III)"),
    "env-bench": ("env_bench_cmd", "measure env control steps/s and render frames/s"),
    "rl-bench": ("rl_bench_cmd", "measure RL throughput: VecEnv kinds, torch threads, env share"),
    "compare": ("compare_cmd", "tables and learning curves of runs against the expert"),
    "train": ("train_cmd", "train PPO/SAC/TQC (+HER) with zoo hyperparameters, checkpoints"),
}


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser; subcommand arguments are added lazily in :func:`main`."""
    parser = argparse.ArgumentParser(prog="relopush", description=__doc__)
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more logging")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (_, help_text) in COMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``relopush`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    known, rest = build_parser().parse_known_args(argv)
    module = importlib.import_module(f"scripts.{COMMANDS[known.command][0]}")
    sub = argparse.ArgumentParser(prog=f"relopush {known.command}",
                                  description=COMMANDS[known.command][1])
    module.add_arguments(sub)
    args = sub.parse_args(rest)
    level = logging.WARNING - 10 * known.verbose
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    return int(module.main(args))


if __name__ == "__main__":
    sys.exit(main())
