"""DAgger by expert take-over: the learner drives, then the expert takes the wheel.

Per-step beta mixing (:mod:`agents.imitation.dagger`) labels every state the learner visits
with the :class:`~agents.imitation.labeller.ExpertLabeller`, which follows a plan cached along
the learner's path; on Push1 those labels disagreed with what the expert does when it drives
(docs/imitation.md, "Why the DAgger labels hurt"). Here the expert does drive: the learner
drives an episode from its reset to a switch step, the expert then plans afresh from the world
as it is (:meth:`~agents.expert.controller.ExpertController.start_here`) and drives to the
end, with the DART noise of the demonstrations on what is executed; the expert's commands from
the switch on are the labels. They are the kind of labels BC learned from, in states the
learner led to (a gated DAgger, as HG-DAgger, Kelly et al. 2019, with a random gate).

Switch steps: the learner first drives the seed's episode alone (its success is the round's
rollout success); the switches are drawn uniformly from ``[0, its length)``, one where it
succeeded and ``failure_switches`` where it failed. A take-over that does not end in success
(the expert gave up, or the time limit) is not stored: its labels would teach a failure.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from agents.datasets.noise import ActionNoise, NoiseConfig
from agents.datasets.recorder import RecordEpisode
from agents.expert.config import ExpertConfig, expert_for_env
from agents.expert.controller import ExpertController
from agents.expert.planning import execution_planner
from agents.imitation.labeller import CountingPlanner, LabelCost
from agents.policies import Policy
from relopush_gym.envs.state_source import EnvStateSource

__all__ = ["Takeover", "TakeoverConfig", "takeover_rollouts"]


@dataclass(frozen=True, slots=True)
class TakeoverConfig:
    """Settings of take-over rollouts.

    Attributes:
        success_switches: Take-overs per seed where the learner alone succeeded.
        failure_switches: Take-overs per seed where it failed (its failures are what to fix).
        noise: DART noise on the expert's executed actions (the datasets' default).
        expert: Expert settings.
    """

    success_switches: int = 1
    failure_switches: int = 4
    noise: NoiseConfig = field(default_factory=lambda: NoiseConfig(
        sigma=0.1, burst_rate=0.02, burst_steps=(3, 10), burst_scale=0.5))
    expert: ExpertConfig = field(default_factory=ExpertConfig)

    def __post_init__(self) -> None:
        if self.success_switches < 0 or self.failure_switches < 0:
            raise ValueError(f"TakeoverConfig switches must be >= 0, got "
                             f"{self.success_switches}, {self.failure_switches}")


@dataclass(frozen=True, slots=True)
class Takeover:
    """One stored take-over: the expert's part of an episode.

    Attributes:
        recorder: From the switch state on; its actions are the expert's labels.
        seed: Reset seed.
        switch: Steps the learner drove before the expert took over.
    """

    recorder: RecordEpisode
    seed: int
    switch: int


def _learner_drives(env: RecordEpisode, policy: Policy, seed: int,
                    options: dict[str, Any] | None, steps: int | None
                    ) -> tuple[Any, dict[str, Any], int, bool]:
    """Reset and let the learner drive ``steps`` steps (None: to the end), unrecorded.

    Returns the last observation and info, the steps driven and whether the episode ended
    (with the env's success in ``info``).
    """
    obs, info = env.reset(seed=seed, options=options)
    noise: Any = env.env  # below the recorder: the learner's steps are not labels
    noise.paused, t, state = True, 0, None
    try:
        while steps is None or t < steps:
            # state and episode_start: a policy with memory (agents.imitation.chunk) starts
            # afresh at the reset and carries its state through the episode.
            action, state = policy.predict(obs, state, np.array([t == 0]), deterministic=True)
            action = np.asarray(action, dtype=np.float32)
            obs, _, terminated, truncated, info = noise.step(action)
            t += 1
            if terminated or truncated:
                return obs, info, t, True
        return obs, info, t, False
    finally:
        noise.paused = False


def _expert_drives(env: RecordEpisode, controller: ExpertController, settle_steps: int
                   ) -> bool:
    """The expert drives from here to the episode's end (recorded); returns its success."""
    controller.start_here()
    idle = 0
    while True:
        action = controller.act()
        if controller.failed or idle > settle_steps:
            return False
        idle = idle + 1 if controller.finished else 0
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return bool(info.get("is_success", False))


class _Rollouts:
    """Take-over rollouts in one env, with one expert controller and its label cost."""

    def __init__(self, env: gym.Env, config: TakeoverConfig) -> None:
        self.env = RecordEpisode(ActionNoise(env, config.noise, seed=0))
        self.config, self.cost = config, LabelCost()
        source = EnvStateSource(self.env)
        expert = expert_for_env(config.expert, self.env)
        planner = execution_planner("relopush", config.expert, source.goal_tolerance)
        self.controller = ExpertController(source, CountingPlanner(planner, self.cost), expert)
        dt = float(self.env.unwrapped.config.control_dt)  # type: ignore[attr-defined]
        self.settle_steps = math.ceil(expert.settle_time_s / dt)

    def seed(self, policy: Policy, seed: int, options: dict[str, Any] | None,
             rng: np.random.Generator) -> tuple[bool, list[Takeover]]:
        """The learner's own success on ``seed`` and the successful take-overs of it."""
        _, info, length, _ = _learner_drives(self.env, policy, seed, options, None)
        solved = bool(info.get("is_success", False))
        n = self.config.success_switches if solved else self.config.failure_switches
        out = []
        for switch in sorted(int(k) for k in rng.integers(0, max(length, 1), size=n)):
            obs, info, _, ended = _learner_drives(self.env, policy, seed, options, switch)
            if ended:
                continue  # the episode ended before the switch
            self.env.restart(obs, info)  # the record starts where the expert takes over
            ok = _expert_drives(self.env, self.controller, self.settle_steps)
            self.cost.labels += self.env.n_steps
            if ok and self.env.n_steps:
                out.append(Takeover(self.env, seed, switch))
                self.env = RecordEpisode(self.env.env, self.env.record_infos)
        return solved, out


def takeover_rollouts(env: gym.Env, policy: Policy, seeds: list[int],
                      config: TakeoverConfig, rng: np.random.Generator,
                      options: Callable[[int], dict[str, Any] | None] = lambda seed: None
                      ) -> tuple[list[bool], list[Takeover], LabelCost]:
    """Take-over rollouts of ``policy`` on ``seeds`` in ``env`` (closed afterwards).

    Args:
        env: A fresh env (its time limit caps learner and expert together).
        policy: The learner.
        seeds: Reset seeds.
        config: Switches, noise and expert settings.
        rng: Draws the switch steps.
        options: Reset options per seed (e.g. an instance line).

    Returns:
        The learner's own success per seed, the stored take-overs and the label cost.
    """
    rollouts = _Rollouts(env, config)
    solved, stored = [], []
    try:
        for seed in seeds:
            ok, takeovers = rollouts.seed(policy, seed, options(seed), rng)
            solved.append(ok)
            stored.extend(takeovers)
    finally:
        rollouts.env.close()
    return solved, stored, rollouts.cost
