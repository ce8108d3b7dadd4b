"""relopush_gym: a 2D pymunk push world for multi-object rearrangement with a car.

Importing the package registers the Gymnasium ids (string entry points, JSON-able kwargs):
``ReloPush-m2-v0`` (the paper's two-box blocker scene, data_2o1r), ``ReloPush-m3-v0``,
``-m4-v0``, ``-m5-v0``, ``-m6-v0``, ``-m8-v0`` and ``ReloPush-Random-v0`` (kwarg ``n_boxes``),
and the short learning tasks ``ReloPush-Reach-v0``, ``ReloPush-Push1-v0``, ``ReloPush-Push2-v0``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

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

#: The learning ids: id -> (entry point, fixed kwargs, max_episode_steps at 10 Hz). Each has a
#: short horizon; room size (``workspace_width/height``) and the distance range
#: (``goal_distance_min/max``) are the difficulty kwargs.
TASK_IDS: dict[str, tuple[str, dict[str, object], int]] = {
    "ReloPush-Reach-v0": ("relopush_gym.reach:ReloPushReachEnv", {"scenario": "reach"}, 300),
    "ReloPush-Push1-v0": ("relopush_gym.env:ReloPushEnv", {"scenario": "push", "n_boxes": 1},
                          600),
    "ReloPush-Push2-v0": ("relopush_gym.env:ReloPushEnv", {"scenario": "push", "n_boxes": 2},
                          1200),
}

#: Every id this package registers: the paper's scenes, then the learning tasks.
ENV_IDS: tuple[str, ...] = (*EPISODE_STEPS, *TASK_IDS)

for _env_id, (_scenario, _steps) in EPISODE_STEPS.items():
    if _env_id not in registry:
        register(
            id=_env_id,
            entry_point="relopush_gym.env:ReloPushEnv",
            max_episode_steps=_steps,
            kwargs={"scenario": _scenario},
        )

for _env_id, (_entry, _kwargs, _steps) in TASK_IDS.items():
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry, max_episode_steps=_steps, kwargs=_kwargs)
