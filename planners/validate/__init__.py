"""The independent plan validator: nothing here comes from the planners it checks.

``replay`` (:func:`validate_plan`: joins, kinematics, forward pushes, the box at the bumper,
walls, overlaps and goals on poses it fills in itself) and ``geometry`` (its own arcs,
footprints and separating-axis depths).
"""

from planners.validate.replay import (
    Problem,
    ValidationReport,
    ValidationRules,
    Violation,
    env_goal_tolerance,
    fill_in,
    validate_plan,
)

__all__ = ["Problem", "ValidationReport", "ValidationRules", "Violation", "env_goal_tolerance",
           "fill_in", "validate_plan"]
