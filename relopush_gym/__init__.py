"""relopush_gym: the world. A 2D pymunk push world for multi-object rearrangement with a car.

Subpackages by concept: ``sim`` (physics, floor friction, vehicle, world state, domain
randomization), ``envs`` (the env classes, their config, observations, rewards, the success
test and the ids), ``tasks`` (scenarios, layouts, the paper's instances, learning tasks) and
``rendering``. At the top: ``geometry`` (vectorised SE(2) on ``(N, 3)`` poses), ``specs``
(car, box and room sizes in SI units), ``validation`` (the range check), ``files`` (atomic
writes).

Importing the package registers the Gymnasium ids (string entry points, JSON-able kwargs):
``ReloPush-m2-v0`` (the paper's two-box blocker scene, data_2o1r), ``ReloPush-m3-v0``,
``-m4-v0``, ``-m5-v0``, ``-m6-v0``, ``-m8-v0`` and ``ReloPush-Random-v0`` (kwarg ``n_boxes``),
and the short learning tasks ``ReloPush-Reach-v0``, ``ReloPush-Push1-v0``, ``ReloPush-Push2-v0``.
The env classes, :class:`Scenario` and :func:`load_instances` are exported lazily (PEP 562), so
``import relopush_gym`` stays cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from relopush_gym.envs.registration import ENV_IDS, EPISODE_STEPS, TASK_IDS, register_ids
from relopush_gym.lazy import lazy_exports

if TYPE_CHECKING:
    from relopush_gym.envs.reach_env import ReloPushReachEnv, ReloPushReachGoalEnv
    from relopush_gym.envs.relopush_env import ReloPushEnv, ReloPushGoalEnv
    from relopush_gym.tasks.instances import load_instances
    from relopush_gym.tasks.scenario import Placement, Scenario

__version__ = "0.1.0"
_EXPORTS = {
    "ReloPushEnv": "relopush_gym.envs.relopush_env",
    "ReloPushGoalEnv": "relopush_gym.envs.relopush_env",
    "ReloPushReachEnv": "relopush_gym.envs.reach_env",
    "ReloPushReachGoalEnv": "relopush_gym.envs.reach_env",
    "Scenario": "relopush_gym.tasks.scenario",
    "Placement": "relopush_gym.tasks.scenario",
    "load_instances": "relopush_gym.tasks.instances",
}
__all__ = ["ENV_IDS", "EPISODE_STEPS", "TASK_IDS", "Placement", "ReloPushEnv", "ReloPushGoalEnv",
           "ReloPushReachEnv", "ReloPushReachGoalEnv", "Scenario", "load_instances"]

register_ids()


__getattr__ = lazy_exports(__name__, _EXPORTS)
