"""agents: everything that acts or learns in the push world.

Owns the ReloPush expert (``agents.expert``), policy specs (``policies``), episode
evaluation of any policy against it (``evaluation``, ``summary``), RL training
(``agents.rl``, shipped models in ``agents/zoo``) and the robustness disturbance
(``disturbance``). Imitation learning, demonstration datasets and the hardware runner go here too
(docs/architecture.md). Depends on ``planners`` and ``relopush_gym``, never the reverse.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from agents.expert.config import ExpertConfig
    from agents.expert.policy import ReloPushExpert

_EXPORTS = {"ReloPushExpert": "agents.expert.policy", "ExpertConfig": "agents.expert.config"}
__all__ = ["ExpertConfig", "ReloPushExpert"]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'agents' has no attribute {name!r}")
