"""The Gymnasium ids and their entry points.

An id's entry point is a factory, not a class: :func:`make_relopush_env` and
:func:`make_reach_env` build the goal-dict variant (:class:`ReloPushGoalEnv`,
:class:`ReloPushReachGoalEnv`, the only ones with ``compute_reward``, which SB3 takes as the
mark of a goal env) when ``obs_mode`` is ``"goal"`` or ``"ego_goal"``, else the plain class.
So ``gym.make(id, obs_mode="goal")`` works for every id, and every class is what it says.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from gymnasium.envs.registration import register, registry

from relopush_gym.envs.config import ENV_METADATA, GOAL_MODES

if TYPE_CHECKING:
    from relopush_gym.envs.reach_env import ReloPushReachEnv
    from relopush_gym.envs.relopush_env import ReloPushEnv

#: Registered id -> (scenario, max_episode_steps at 10 Hz). The paper's real executions took
#: 97-275 s; 9000 steps (900 s) is over 3x the longest of them for every scenario. Pass
#: ``max_episode_steps=`` to ``gym.make`` for shorter (e.g. RL) episodes.
EPISODE_STEPS = {
    "ReloPush-m2-v0": ("m2", 9000),
    "ReloPush-m3-v0": ("m3", 9000),
    "ReloPush-m4-v0": ("m4", 9000),
    "ReloPush-m5-v0": ("m5", 9000),
    "ReloPush-m6-v0": ("m6", 9000),
    "ReloPush-m8-v0": ("m8", 9000),
    "ReloPush-Random-v0": ("random", 9000),
}

_PUSH = "relopush_gym.envs.registration:make_relopush_env"
_REACH = "relopush_gym.envs.registration:make_reach_env"
#: The learning ids: id -> (entry point, fixed kwargs, max_episode_steps at 10 Hz). Each has a
#: short horizon; room size (``workspace_width/height``) and the distance range
#: (``goal_distance_min/max``) are the difficulty kwargs.
TASK_IDS: dict[str, tuple[str, dict[str, object], int]] = {
    "ReloPush-Reach-v0": (_REACH, {"scenario": "reach"}, 300),
    "ReloPush-Push1-v0": (_PUSH, {"scenario": "push", "n_boxes": 1}, 600),
    "ReloPush-Push2-v0": (_PUSH, {"scenario": "push", "n_boxes": 2}, 1200),
}

#: Every id this package registers: the paper's scenes, then the learning tasks.
ENV_IDS: tuple[str, ...] = (*EPISODE_STEPS, *TASK_IDS)


def make_relopush_env(**kwargs: Any) -> ReloPushEnv:
    """The push env for ``kwargs`` (:class:`ReloPushGoalEnv` in a goal observation mode)."""
    from relopush_gym.envs.relopush_env import ReloPushEnv, ReloPushGoalEnv

    cls = ReloPushGoalEnv if kwargs.get("obs_mode") in GOAL_MODES else ReloPushEnv
    return cls(**kwargs)


def make_reach_env(**kwargs: Any) -> ReloPushReachEnv:
    """The Reach env for ``kwargs`` (:class:`ReloPushReachGoalEnv` in a goal mode)."""
    from relopush_gym.envs.reach_env import ReloPushReachEnv, ReloPushReachGoalEnv

    cls = ReloPushReachGoalEnv if kwargs.get("obs_mode") in GOAL_MODES else ReloPushReachEnv
    return cls(**kwargs)


# gym.make reads an entry point's render modes from its ``metadata``, as it would a class's;
# the factories import the env modules only when called, so registering the ids stays cheap.
make_relopush_env.metadata = ENV_METADATA  # type: ignore[attr-defined]
make_reach_env.metadata = ENV_METADATA  # type: ignore[attr-defined]


def register_ids() -> None:
    """Register every id once (importing :mod:`relopush_gym` calls this)."""
    for env_id, (scenario, steps) in EPISODE_STEPS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=_PUSH, max_episode_steps=steps,
                     kwargs={"scenario": scenario})
    for env_id, (entry, kwargs, steps) in TASK_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry, max_episode_steps=steps, kwargs=kwargs)
