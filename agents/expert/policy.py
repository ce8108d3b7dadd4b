"""The ReloPush expert as a policy: SB3's ``predict`` over one controller per env.

:class:`ReloPushExpert` runs wherever an SB3 model does (``evaluate_policy``, demonstration
collection, the hardware runner) and never parses observations: each env index has an
:class:`~agents.expert.controller.ExpertController` that reads the world through a
:class:`~relopush_gym.envs.state_source.StateSource` (the env in this process, a VecEnv worker, or
the real car's motion capture).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.expert.config import ExecutionStats, ExpertConfig
from agents.expert.controller import ExpertController
from agents.expert.planning import Planner, execution_planner
from agents.expert.sources import is_vec_env, sources_for
from planners.plan import Plan, Segment
from relopush_gym.envs.state_source import StateSource

__all__ = ["ReloPushExpert"]


class ReloPushExpert:
    """Plan-and-track policy with SB3's ``predict``; closed loop over contact and drift.

    Args:
        env: What it acts in: a Gymnasium env (possibly wrapped) or an SB3 VecEnv of n >= 1
            envs (one controller per index). None when ``source`` is given.
        planner: Any object with ``plan(scenario, time_budget_s)``; default: ReloPush set up
            for execution (:func:`~agents.expert.planning.execution_planner`) with the goal
            tolerance of the (first) state source.
        config: Closed-loop settings.
        source: Read the world from this state source instead of an env (e.g. motion
            capture on the real car); actions are then unbatched ``(2,)``.

    Raises:
        ValueError: Neither or both of ``env`` and ``source`` given.
    """

    def __init__(self, env: Any = None, planner: Planner | None = None,
                 config: ExpertConfig | None = None, *,
                 source: StateSource | None = None) -> None:
        if (env is None) == (source is None):
            raise ValueError("ReloPushExpert needs exactly one of env and source")
        self.config = config or ExpertConfig()
        self._vec = env is not None and is_vec_env(env)
        self._space = None if env is None or self._vec else env.observation_space
        sources = sources_for(env) if source is None else [source]
        self.planner = planner or execution_planner("relopush", self.config,
                                                    sources[0].goal_tolerance)
        self.controllers = [ExpertController(s, self.planner, self.config) for s in sources]

    # The first (for a plain env, the only) controller's episode, for callers that drive one.
    @property
    def stats(self) -> ExecutionStats:
        """Counters of env 0's current episode."""
        return self.controllers[0].stats

    @property
    def plan(self) -> Plan | None:
        """Env 0's current plan (None before the first plan or after a failure)."""
        return self.controllers[0].plan

    @property
    def push_progress(self) -> tuple[Segment, float] | None:
        """Env 0's push segment being driven and the fraction [0, 1] of its current run."""
        return self.controllers[0].push_progress

    @property
    def finished(self) -> bool:
        """Whether env 0's plan is used up and nothing is pending."""
        return self.controllers[0].finished

    @property
    def failed(self) -> bool:
        """Whether the expert gave up env 0's episode."""
        return self.controllers[0].failed

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """SB3 ``predict``: the actions for the envs' current states.

        Args:
            observation: Ignored except for its shape: a batched observation (from a VecEnv,
                or with a leading dimension of 1) gets batched actions ``(n, 2)``.
            state: Passed through (the expert keeps its own state per env).
            episode_start: SB3's per-env episode-start flags; a true flag makes that env's
                controller plan afresh.
            deterministic: Ignored; the expert is deterministic.

        Returns:
            ``(action, state)`` with float32 actions ``(2,)`` or ``(n, 2)``.
        """
        if episode_start is not None:
            flags = np.broadcast_to(np.asarray(episode_start, dtype=bool).ravel(),
                                    (len(self.controllers),))
            for controller, flag in zip(self.controllers, flags, strict=True):
                if flag:
                    controller.new_episode()
        actions = np.stack([c.act() for c in self.controllers])
        return (actions if self._is_batched(observation) else actions[0]), state

    def act(self) -> np.ndarray:
        """The normalised action ``(2,)`` for env 0's current world state."""
        return self.controllers[0].act()

    def _is_batched(self, observation: Any) -> bool:
        if self._vec:
            return True
        space = self._space
        if space is None:
            return False
        if isinstance(observation, dict):
            key = next(iter(observation))
            return bool(np.ndim(observation[key]) == len(space[key].shape) + 1)
        return bool(np.ndim(observation) == len(space.shape) + 1)
