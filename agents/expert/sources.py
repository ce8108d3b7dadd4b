"""State sources for the expert from whatever it is handed: an env, a wrapper or an SB3 VecEnv.

A VecEnv gives one source per env index. A ``DummyVecEnv`` is read in this process; any other
VecEnv (``SubprocVecEnv``, or one behind ``VecNormalize``) through ``get_attr``, which
reaches the env through its Gymnasium wrappers.
"""

from __future__ import annotations

import math
from typing import Any

from relopush_gym.envs.state_source import EnvStateSource, GoalTolerance, StateSource
from relopush_gym.sim.state import WorldState
from relopush_gym.specs import CarSpec
from relopush_gym.tasks.scenario import Scenario


def is_vec_env(env: Any) -> bool:
    """Whether ``env`` is an SB3 VecEnv (duck-typed: SB3 stays an optional dependency)."""
    return hasattr(env, "num_envs") and hasattr(env, "get_attr") and hasattr(env, "step_async")


def sources_for(env: Any) -> list[StateSource]:
    """One state source per env: ``[EnvStateSource]`` for a Gymnasium env, n for a VecEnv."""
    if not is_vec_env(env):
        return [EnvStateSource(env)]
    inner = getattr(env, "unwrapped", env)
    local = getattr(inner, "envs", None)
    if local is not None:
        return [EnvStateSource(e) for e in local]
    return [VecEnvStateSource(env, i) for i in range(int(env.num_envs))]


class VecEnvStateSource:
    """Env ``index`` of a VecEnv whose envs live in other processes, read with ``get_attr``.

    The scenario is fetched once per episode (a new episode shows as the world's clock going
    back), since every ``get_attr`` is a round trip to the worker process.
    """

    def __init__(self, venv: Any, index: int) -> None:
        self._venv, self._index = venv, index
        self._scenario: Scenario | None = None
        self._t = math.inf
        self._config: Any = None

    def _get(self, name: str) -> Any:
        return self._venv.get_attr(name, indices=[self._index])[0]

    @property
    def world_state(self) -> WorldState:
        """The env's world after its last reset or step.

        With the env kwarg ``noisy_state_source`` it is the noisy observed poses, as in
        :class:`EnvStateSource`.
        """
        noisy = self._env_config().randomization_settings.noisy_state_source
        world: WorldState = self._get("observed_state" if noisy else "world_state")
        if world.t < self._t:
            self._scenario = None
        self._t = world.t
        return world

    @property
    def scenario(self) -> Scenario:
        """The env's current scenario (cached for the episode)."""
        if self._scenario is None:
            self._scenario = self._get("scenario")
        return self._scenario

    @property
    def car(self) -> CarSpec:
        """The env's car spec."""
        return self._env_config().car

    @property
    def control_dt(self) -> float:
        """The env's step period [s]."""
        return float(self._env_config().control_dt)

    @property
    def goal_tolerance(self) -> GoalTolerance:
        """The env's success test (``EnvConfig.goal_tolerance``, the one definition)."""
        tol: GoalTolerance = self._env_config().goal_tolerance
        return tol

    def _env_config(self) -> Any:
        if self._config is None:
            self._config = self._get("config")
        return self._config
