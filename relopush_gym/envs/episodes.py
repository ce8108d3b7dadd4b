"""Where an episode's scenario comes from: ``reset(options={"scenario": ...})`` or a draw.

:func:`scenario_option` checks a caller's scenario against the env (box count, walls) and
gives it the env's car and box; :func:`draw_scenario` draws one from the env's
``np_random``: a jittered paper layout, a random room, or a Push task.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from relopush_gym.envs.config import EnvConfig
from relopush_gym.tasks.layouts import RandomLayoutParams, nominal_scenario, random_scenario
from relopush_gym.tasks.learning import TaskParams, push_scenario
from relopush_gym.tasks.scenario import Scenario, fit_goals

#: The keys ``reset(options=...)`` accepts.
RESET_OPTIONS = ("scenario",)


def scenario_option(options: dict[str, Any] | None, cfg: EnvConfig) -> Scenario | None:
    """The scenario in ``options`` fitted to the env (None if it gives none).

    Raises:
        ValueError: An unknown option, a non-Scenario, another box count or other walls.
    """
    opts = dict(options or {})
    unknown = sorted(set(opts) - set(RESET_OPTIONS))
    if unknown:
        raise ValueError(f"unknown reset options {unknown}; known: {list(RESET_OPTIONS)}")
    s = opts.get("scenario")
    if s is None:
        return None
    if not isinstance(s, Scenario):
        raise ValueError(f"options['scenario'] must be a Scenario, got {type(s).__name__}")
    if s.n_boxes != cfg.box_count:
        raise ValueError(f"scenario has {s.n_boxes} boxes; this env observes {cfg.box_count}")
    if s.workspace != cfg.workspace:
        raise ValueError(f"scenario workspace {s.workspace} != env workspace {cfg.workspace}")
    if s.car != cfg.car or s.box_spec != cfg.box_spec:
        s = Scenario(s.boxes, s.goals, s.assignment, s.robot, s.workspace, cfg.car,
                     cfg.box_spec, s.overlap_tolerance)
    return fit_goals(s)


def draw_scenario(cfg: EnvConfig, rng: np.random.Generator) -> Scenario:
    """A new layout of ``cfg.scenario`` (``random``, ``push`` or a paper name) from ``rng``."""
    n = cfg.box_count
    if cfg.scenario == "random":
        params = RandomLayoutParams(n_boxes=n, max_tries=cfg.max_generation_tries)
        return random_scenario(rng, params, cfg.workspace, cfg.car, cfg.box_spec)
    if cfg.scenario == "push":
        task = TaskParams(n, cfg.goal_distance_min, cfg.goal_distance_max,
                          max_tries=cfg.max_generation_tries)
        return push_scenario(rng, task, cfg.workspace, cfg.car, cfg.box_spec)
    return nominal_scenario(cfg.scenario, rng, cfg.jitter, cfg.workspace, cfg.car, cfg.box_spec)
