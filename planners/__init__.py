"""planners: planning only. ReloPush, its baselines NPR and MP, plans and their validation.

Subpackages by concept: ``geometry`` (Dubins, Reeds-Shepp, collision, the OMPL adapter),
``search`` (Hybrid A*), ``relopush`` (the ReloPush algorithm), ``push_reach`` (the
exhaustive box-pose search behind relocated pushes and failure certificates) and
``validate`` (the independent ``validate_plan``). At the top: ``config`` (PlannerConfig),
``plan`` (Plan, Segment, PlanFailure), ``certificate`` (is a failed instance provably
infeasible), ``baselines`` (NPR, MP), ``reach_planner`` (Hybrid A* to one car pose) and
``clock`` (budgets that do not count kernel compiles). The public names are imported
lazily (PEP 562) so ``import planners`` stays cheap: the planner classes pull in the numba
kernels only when first used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from relopush_gym.lazy import lazy_exports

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
PLANNER_NAMES = ("relopush", "npr", "mp")

__all__ = [
    "Certificate", "Certifier", "FailureClass", "FailureReason", "MPPlanner", "NPRPlanner",
    "PLANNER_NAMES", "Plan", "PlanFailure", "PlanMetrics", "PlannerConfig", "ReloPushPlanner",
    "Segment", "SegmentKind", "ValidationReport", "Violation", "make_planner", "validate_plan",
]


__getattr__ = lazy_exports(__name__, _EXPORTS)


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
