"""``relopush run``: plan and execute one episode with the ReloPush expert; metrics and media.

Example::

    relopush run --env ReloPush-m8-v0 --seed 0 --video out/m8.mp4 --plot out/m8.png

``--instances FILE --index K`` plays line K of an instance file (``m2`` .. ``m8`` name the
bundled paper files) instead of the env's jittered nominal layout.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.evaluation import EpisodeTrace, run_episode
from agents.expert import ReloPushExpert, execution_planner, expert_config
from relopush_gym.files import commit
from scripts.cli import args as a
from scripts.cli.eval_cmd import add_expert_arguments, machine
from scripts.cli.kernels import compile_row
from scripts.cli.progress import Progress

PUSH_RGB = (220, 60, 40)
FREE_RGB = (40, 90, 220)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``relopush run``."""
    parser.add_argument("--env", type=a.env_id, default="ReloPush-m3-v0",
                        help="registered env id")
    parser.add_argument("--seed", type=a.seed, default=0, help="reset seed")
    parser.add_argument("--instances", type=a.instances, default=None,
                        help="instance file or m2..m8 for the bundled paper files")
    parser.add_argument("--index", type=a.int_range(0), default=None,
                        help="instance line (0-based; default 0; needs --instances)")
    add_expert_arguments(parser)
    parser.add_argument("--video", type=a.media_path, default=None, help="write an mp4 here")
    parser.add_argument("--speedup", type=a.float_range(0.0, 1000.0, lo_open=True),
                        default=4.0, help="video playback speed relative to simulated time")
    parser.add_argument("--plot", type=a.media_path, default=None, help="write a png plot here")
    parser.add_argument("--json", action="store_true", help="print the metrics as JSON")


def check(args: argparse.Namespace) -> None:
    """``--index`` needs ``--instances`` and must be one of its lines."""
    a.check_index(args.index, args.instances)


def _options(args: argparse.Namespace) -> dict[str, Any] | None:
    if args.instances is None:
        return None
    from relopush_gym.tasks.instances import load_instances

    return {"scenario": load_instances(args.instances.path)[args.index or 0]}


class _Recorder:
    """Per-step callback: progress bar, plan overlay and video frames."""

    def __init__(self, path: Path | None, fps: float, max_steps: int | None) -> None:
        self._plan: Any = None
        self._writer: Any = None
        self._bar = Progress(max_steps or 0, "episode", "step")
        self.part: Path | None = None
        if path is not None:
            import imageio.v2 as imageio

            path.parent.mkdir(parents=True, exist_ok=True)
            self.part = path.with_name(path.stem + ".part" + path.suffix)
            self._writer = imageio.get_writer(self.part, fps=fps, codec="libx264",
                                              macro_block_size=8, quality=6)

    def __call__(self, env: gym.Env, expert: ReloPushExpert) -> None:
        self._bar.update()
        if self._writer is None:
            return
        if expert.plan is not self._plan:
            self._plan = expert.plan
            base: Any = env.unwrapped
            base.set_overlays(_overlays(expert))
        self._writer.append_data(np.asarray(env.render()))

    def close(self, path: Path | None) -> None:
        self._bar.close()
        if self._writer is not None and self.part is not None and path is not None:
            self._writer.close()
            commit(self.part, path)


def _overlays(expert: ReloPushExpert) -> list[tuple[np.ndarray, tuple[int, int, int]]]:
    if expert.plan is None:
        return []
    return [(s.path, PUSH_RGB if s.pushing else FREE_RGB) for s in expert.plan.segments]


def _print_metrics(trace: EpisodeTrace, as_json: bool, command_s: float) -> None:
    m = trace.metrics
    if as_json:
        print(json.dumps(m.to_json()))
        return
    rt = m.execution_time_s / max(m.wall_time_s, 1e-9)
    rows = [
        ("success", m.success), ("planner solved", m.planner_solved),
        ("execution time [s, simulated]", f"{m.execution_time_s:.1f}"),
        ("contact losses", m.n_contact_losses), ("re-plans", m.n_replans),
        ("re-plan reasons", ", ".join(m.replan_reasons) or "-"),
        ("driven length [m]", f"{m.driven_length_m:.2f}"),
        ("max box error [m]", f"{m.max_box_error_m:.3f}"),
        ("planning time [s]", f"{m.planning_time_s:.3f}"),
        ("final position errors [m]", " ".join(f"{e:.3f}" for e in m.final_position_errors_m)),
        ("final yaw errors [deg]",
         " ".join(f"{np.degrees(e):.1f}" for e in m.final_yaw_errors_rad)),
        ("wall-contact steps", m.wall_contact_steps), ("env steps", m.n_steps),
        ("wall time [s]", f"{m.wall_time_s:.2f}"), compile_row(),
        ("whole command [s]", f"{command_s:.1f}"),
        ("real-time factor", f"{rt:.1f}x"),
    ]
    for key, value in rows:
        print(f"{key:<30}{value}")
    print(f"machine: {machine()}")


def main(args: argparse.Namespace) -> int:
    """Plan, execute, report; write the video and plot when asked."""
    started = time.perf_counter()
    options = _options(args)
    env = gym.make(args.env, render_mode="rgb_array" if args.video else None)
    config = expert_config(time_budget_s=args.time_budget, planner_margin=args.margin,
                           cruise_speed=args.cruise_speed)
    expert = ReloPushExpert(env, execution_planner(args.planner, config), config)
    base: Any = env.unwrapped
    fps = args.speedup / float(base.config.control_dt)
    recorder = _Recorder(args.video, fps, env.spec.max_episode_steps if env.spec else None)
    try:
        trace = run_episode(env, expert, seed=args.seed, options=options, on_step=recorder)
    finally:
        recorder.close(args.video)
    scenario = base.scenario
    env.close()
    _print_metrics(trace, args.json, time.perf_counter() - started)
    if args.plot is not None:
        from scripts.cli.plotting import plot_execution

        plot_execution(scenario, expert.plan, trace, args.plot)
    if args.video is not None:
        print(f"wrote {args.video}")
    if args.plot is not None:
        print(f"wrote {args.plot}")
    return 0 if trace.metrics.success else 1
