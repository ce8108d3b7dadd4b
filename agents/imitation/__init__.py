"""agents.imitation: policies learned from demonstrations (behaviour cloning and DAgger).

Owns the car-relative features of the state observation (``features``), reading Minari
datasets into training arrays (``data``), the typed BC trainer on SB3's
``ActorCriticPolicy`` (``bc``), saving and loading those policies as SB3 PPO zips and running
them through the evaluation harness (``policy``), the expert labeller that re-plans from any
visited state with a plan cache and cost counters (``labeller``) and DAgger (``dagger``).
See docs/imitation.md.

The main names are exported lazily (torch and SB3 load on first use).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from relopush_gym.lazy import lazy_exports

if TYPE_CHECKING:
    from agents.imitation.bc import BCConfig, train_bc
    from agents.imitation.dagger import DAggerConfig, dagger_round
    from agents.imitation.data import Demonstrations
    from agents.imitation.labeller import ExpertLabeller
    from agents.imitation.pipeline import run_bc, run_dagger
    from agents.imitation.policy import load_policy, save_policy
    from agents.imitation.takeover import TakeoverConfig

_EXPORTS = {
    "BCConfig": "agents.imitation.bc",
    "train_bc": "agents.imitation.bc",
    "DAggerConfig": "agents.imitation.dagger",
    "dagger_round": "agents.imitation.dagger",
    "TakeoverConfig": "agents.imitation.takeover",
    "Demonstrations": "agents.imitation.data",
    "ExpertLabeller": "agents.imitation.labeller",
    "load_policy": "agents.imitation.policy",
    "save_policy": "agents.imitation.policy",
    "run_bc": "agents.imitation.pipeline",
    "run_dagger": "agents.imitation.pipeline",
}
__all__ = [
    "BCConfig", "DAggerConfig", "Demonstrations", "ExpertLabeller", "TakeoverConfig",
    "dagger_round", "load_policy", "run_bc", "run_dagger", "save_policy", "train_bc",
]

__getattr__ = lazy_exports(__name__, _EXPORTS)
