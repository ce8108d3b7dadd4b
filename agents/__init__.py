"""agents: everything that acts or learns in the push world.

Owns the ReloPush expert (``agents.expert``), policy specs (``policies``), episode
evaluation of any policy against it (``evaluation``, ``summary``), RL training
(``agents.rl``, shipped models in ``agents/zoo``) and the robustness disturbance
(``disturbance``). Imitation learning, demonstration datasets and the hardware runner go here too
(docs/architecture.md). Depends on ``planners`` and ``relopush_gym``, never the reverse.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from relopush_gym.lazy import lazy_exports

if TYPE_CHECKING:
    from agents.episode_metrics import EpisodeMetrics
    from agents.evaluation import EvalSpec, evaluate, run_episode
    from agents.expert.config import ExpertConfig
    from agents.expert.policy import ReloPushExpert
    from agents.policies import Policy, PolicySpecError, parse_policy

_EXPORTS = {
    "ReloPushExpert": "agents.expert.policy",
    "ExpertConfig": "agents.expert.config",
    "evaluate": "agents.evaluation",
    "run_episode": "agents.evaluation",
    "EvalSpec": "agents.evaluation",
    "EpisodeMetrics": "agents.episode_metrics",
    "parse_policy": "agents.policies",
    "Policy": "agents.policies",
    "PolicySpecError": "agents.policies",
}
__all__ = [
    "EpisodeMetrics", "EvalSpec", "ExpertConfig", "Policy", "PolicySpecError", "ReloPushExpert",
    "evaluate", "parse_policy", "run_episode",
]

__getattr__ = lazy_exports(__name__, _EXPORTS)
