"""Where one box can be pushed: the exhaustive box-pose search with face changes.

``search`` (:class:`PushReachSearch`, :class:`PushReachConfig`, :class:`PushReach`) is the
certificate's proof that a box cannot reach its goal and the planner's relocated pushes;
``_kernel`` holds its numba kernels and ``_state`` its reached-state storage.
"""

from planners.push_reach._state import Opening
from planners.push_reach.search import (
    PushReach,
    PushReachConfig,
    PushReachSearch,
    canonical,
    closed_mask,
    opening,
)

__all__ = ["Opening", "PushReach", "PushReachConfig", "PushReachSearch", "canonical", "closed_mask",
           "opening"]
