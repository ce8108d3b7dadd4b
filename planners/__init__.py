"""planners: planning only. ReloPush, its baselines NPR and MP, plans and their validation.

Subpackages by concept: ``geometry`` (Dubins, Reeds-Shepp, collision, the OMPL adapter),
``search`` (Hybrid A*), ``relopush`` (the ReloPush algorithm). At the top: ``config``
(PlannerConfig), ``plan`` (Plan, Segment, PlanFailure), ``validate`` (validate_plan),
``certificate`` (is a failed instance provably infeasible), ``baselines`` (NPR, MP) and
``benchmark`` (Tables I-II runs). The public names are imported lazily (PEP 562) so
``import planners`` stays cheap: the planner classes pull in the numba kernels only when
first used.

``planners.ReloPushExpert`` and ``planners.ExpertConfig`` are deprecated aliases of
``agents.ReloPushExpert`` and ``agents.ExpertConfig`` (the expert is a policy, so it moved
to ``agents.expert``); they warn and go away in the next release.
"""

from __future__ import annotations

import importlib
import warnings
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from planners.baselines import MPPlanner, NPRPlanner
    from planners.certificate import Certificate, Certifier, FailureClass
    from planners.config import PlannerConfig
    from planners.plan import FailureReason, Plan, PlanFailure, PlanMetrics, Segment, SegmentKind
    from planners.relopush.planner import GraphPlanner, ReloPushPlanner
    from planners.validate import ValidationReport, Violation, validate_plan

_EXPORTS = {
    "PlannerConfig": "planners.config",
    "Plan": "planners.plan",
    "PlanFailure": "planners.plan",
    "FailureReason": "planners.plan",
    "Segment": "planners.plan",
    "SegmentKind": "planners.plan",
    "PlanMetrics": "planners.plan",
    "ReloPushPlanner": "planners.relopush.planner",
    "NPRPlanner": "planners.baselines",
    "MPPlanner": "planners.baselines",
    "validate_plan": "planners.validate",
    "ValidationReport": "planners.validate",
    "Violation": "planners.validate",
    "Certifier": "planners.certificate",
    "Certificate": "planners.certificate",
    "FailureClass": "planners.certificate",
}
#: Deprecated aliases (one release): name -> where it lives now.
_MOVED = {"ReloPushExpert": "agents.expert.policy", "ExpertConfig": "agents.expert.config"}
PLANNER_NAMES = ("relopush", "npr", "mp")

__all__ = [
    "Certificate", "Certifier", "FailureClass", "FailureReason", "MPPlanner", "NPRPlanner",
    "PLANNER_NAMES", "Plan", "PlanFailure", "PlanMetrics", "PlannerConfig", "ReloPushPlanner",
    "Segment", "SegmentKind", "ValidationReport", "Violation", "make_planner", "validate_plan",
]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    if name in _MOVED:  # lazy, so planners never imports agents unless asked for an alias
        warnings.warn(f"planners.{name} is deprecated and will be removed in the next release; "
                      f"use agents.{name}", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module 'planners' has no attribute {name!r}")


def make_planner(name: str, config: PlannerConfig | None = None) -> GraphPlanner:
    """The planner called ``name`` ("relopush", "npr" or "mp") with ``config``.

    Raises:
        ValueError: an unknown name.
    """
    from planners.baselines import MPPlanner, NPRPlanner
    from planners.relopush.planner import ReloPushPlanner

    classes: dict[str, type[GraphPlanner]] = {
        "relopush": ReloPushPlanner, "npr": NPRPlanner, "mp": MPPlanner}
    if name not in classes:
        raise ValueError(f"unknown planner {name!r}; choose one of {', '.join(PLANNER_NAMES)}")
    return classes[name](config)
