"""agents.expert: the ReloPush expert, a scripted closed-loop policy with SB3's ``predict``.

Owns the policy facade (``policy.ReloPushExpert``, one controller per env index), the control
loop of one env (``controller``), its settings and counters (``config``), how it gets plans
(``planning``), the pure-pursuit path tracker (``tracker``), the pure execution helpers
(``execution``) and the state sources it reads the world from (``sources``; the protocol is
``relopush_gym.envs.state_source``). Public names are imported lazily.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from relopush_gym.lazy import lazy_exports

if TYPE_CHECKING:
    from agents.expert.config import ExecutionStats, ExpertConfig, expert_config
    from agents.expert.planning import execution_planner
    from agents.expert.policy import ReloPushExpert

_EXPORTS = {
    "ReloPushExpert": "agents.expert.policy",
    "ExpertConfig": "agents.expert.config",
    "ExecutionStats": "agents.expert.config",
    "expert_config": "agents.expert.config",
    "execution_planner": "agents.expert.planning",
}
__all__ = ["ExecutionStats", "ExpertConfig", "ReloPushExpert", "execution_planner", "expert_config"]


__getattr__ = lazy_exports(__name__, _EXPORTS)
