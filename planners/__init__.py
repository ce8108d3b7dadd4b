"""planners: ReloPush, its baselines NPR and MP, Hybrid A*, Dubins geometry and a path tracker.

The public names are imported lazily (PEP 562) so ``import planners`` stays cheap: the
planner classes pull in the numba kernels only when first used.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from planners.baselines import MPPlanner, NPRPlanner
    from planners.config import PlannerConfig
    from planners.expert import ReloPushExpert
    from planners.expert_config import ExpertConfig
    from planners.plan import FailureReason, Plan, PlanFailure, PlanMetrics, Segment, SegmentKind
    from planners.relopush import GraphPlanner, ReloPushPlanner
    from planners.validate import ValidationReport, validate_plan

_EXPORTS = {
    "PlannerConfig": "planners.config",
    "Plan": "planners.plan",
    "PlanFailure": "planners.plan",
    "FailureReason": "planners.plan",
    "Segment": "planners.plan",
    "SegmentKind": "planners.plan",
    "PlanMetrics": "planners.plan",
    "ReloPushPlanner": "planners.relopush",
    "NPRPlanner": "planners.baselines",
    "MPPlanner": "planners.baselines",
    "validate_plan": "planners.validate",
    "ValidationReport": "planners.validate",
    "ReloPushExpert": "planners.expert",
    "ExpertConfig": "planners.expert_config",
}
PLANNER_NAMES = ("relopush", "npr", "mp")

__all__ = [
    "ExpertConfig", "FailureReason", "MPPlanner", "NPRPlanner", "PLANNER_NAMES", "Plan",
    "PlanFailure", "PlanMetrics", "PlannerConfig", "ReloPushExpert", "ReloPushPlanner", "Segment",
    "SegmentKind", "ValidationReport", "make_planner", "validate_plan",
]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'planners' has no attribute {name!r}")


def make_planner(name: str, config: PlannerConfig | None = None) -> GraphPlanner:
    """The planner called ``name`` ("relopush", "npr" or "mp") with ``config``.

    Raises:
        ValueError: an unknown name.
    """
    from planners.baselines import MPPlanner, NPRPlanner
    from planners.relopush import ReloPushPlanner

    classes: dict[str, type[GraphPlanner]] = {
        "relopush": ReloPushPlanner, "npr": NPRPlanner, "mp": MPPlanner}
    if name not in classes:
        raise ValueError(f"unknown planner {name!r}; choose one of {', '.join(PLANNER_NAMES)}")
    return classes[name](config)
