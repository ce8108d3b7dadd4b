"""The ``relopush`` command: one subcommand per module in :mod:`scripts.cli`.

Each subcommand module defines ``add_arguments(parser)`` and ``main(args) -> int``, and may
define ``check(args)``, which validates the arguments before anything runs. Every bad
argument ends in one line on stderr and exit code 2 (``scripts.cli.args``); Ctrl-C ends in one
line and 130, keeping what finished; so does SIGTERM (a process started with SIGINT ignored,
as a shell's background job is, keeps ignoring it). A module is imported only when its
subcommand runs, so ``relopush --help`` stays fast.
"""

from __future__ import annotations

import importlib
import logging
import signal
import sys
from types import FrameType

from scripts.cli.args import OneLineParser, UsageError
from scripts.cli.kernels import announce_compiles

#: subcommand -> (module under ``scripts.cli``, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("run_cmd", "plan and execute one episode with the expert; print metrics, write media"),
    "plan": ("plan_cmd", "plan one paper instance and print its metrics"),
    "bench": ("bench_cmd", "benchmark planners on instance files (Tables I and II)"),
    "eval": ("eval_cmd", "evaluate a policy in the env over many episodes (Table III)"),
    "env-bench": ("env_bench_cmd", "measure env control steps/s and render frames/s"),
    "collect": ("collect_cmd", "record expert demonstrations as a Minari dataset"),
    "imitate": ("imitate_cmd", "behaviour cloning or DAgger from Minari datasets"),
    "imitate-chunk": ("chunk_cmd", "chunked policies (history, action chunks, diffusion head)"),
    "teleop": ("teleop_cmd", "drive the car from the keyboard and record a Minari dataset"),
    "hardware": ("hardware_cmd", "drive a policy on a MuSHR car over ROS 1 (or --dry-run)"),
    "sim-car": ("sim_car_cmd", "serve a simulated MuSHR car over ROS 1 (env physics)"),
    "hardware-bench": ("hardware_bench_cmd", "watchdog fault-to-zero times on a loopback master"),
    "sweep": ("sweep_cmd", "training sweep: one SB3 run per hyperparameter point and seed"),
    "reproduce": ("reproduce_cmd", "rerun the paper's tables and figures into docs/results.md"),
    "rl-bench": ("rl_bench_cmd", "measure RL throughput: VecEnv kinds, torch threads, env share"),
    "compare": ("compare_cmd", "tables and learning curves of runs against the expert"),
    "train": ("train_cmd", "train PPO/SAC/TQC (+HER) with zoo hyperparameters, checkpoints"),
    "tune": ("tune_cmd", "Optuna study of PPO hyperparameters (median pruner, resumable)"),
}
EXIT_USAGE, EXIT_INTERRUPTED = 2, 130


def build_parser() -> OneLineParser:
    """The top-level parser; subcommand arguments are added lazily in :func:`main`."""
    parser = OneLineParser(prog="relopush", description=__doc__)
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more logging")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (_, help_text) in COMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    return parser


def _terminate(signum: int, frame: FrameType | None) -> None:
    """SIGTERM stops a run like Ctrl-C: workers stopped, finished records kept."""
    del signum, frame
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``relopush`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    known, rest = build_parser().parse_known_args(argv)
    prog = f"relopush {known.command}"
    module = importlib.import_module(f"scripts.cli.{COMMANDS[known.command][0]}")
    sub = OneLineParser(prog=prog, description=COMMANDS[known.command][1])
    module.add_arguments(sub)
    args = sub.parse_args(rest)
    level = logging.WARNING - 10 * known.verbose
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    from agents.runner import OutputError, RunInterrupted

    announce_compiles()
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
        signal.signal(signal.SIGTERM, _terminate)
    try:
        if hasattr(module, "check"):
            module.check(args)
        return int(module.main(args))
    except (UsageError, OutputError) as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except RunInterrupted as e:
        print(f"{prog}: {e}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
