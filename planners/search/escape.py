"""Escape targets: open poses a few short moves from a goal in a tight pocket.

Some goals sit in pockets the main lattice cannot leave: a pushing pose with the rear
bumper at a wall and a box 1 cm beyond a full primitive ahead. Every primitive from such a
goal collides, so the search can only end there by an analytic shot from a pose that
happens to line up, which took 6 000 to over 40 000 expansions on the paper's m8 instances.
A breadth-first search from the goal over shorter primitives (``escape_step``), both
directions, finds poses from which most main primitives are free; the car drives from such a
pose back along the short moves into the goal, so each is a shot target with that run as its
end. They are offered at once for a goal that no main primitive leaves, else only after
``escape_after`` expansions, so a query from an open goal that ends sooner plans exactly as
without them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache, partial

import numpy as np

from planners.geometry.collision import CollisionWorld
from planners.search import _escape_kernel as EK
from planners.search.config import HybridAStarConfig
from planners.search.support import FloatArray, KernelArgs, Lattice, Run

#: closed-set cell of the escape search [m] and its heading bins: finer than the main
#: lattice, whose 0.1 m cells are as large as the pockets it has to leave
ESCAPE_XY_RESOLUTION = 0.03
ESCAPE_YAW_BINS = 144
#: nodes the escape search may create (each costs up to one swept check per primitive)
ESCAPE_MAX_NODES = 600
#: main primitives that must be free from a pose for it to count as open (of 2 n_steer)
ESCAPE_MIN_FREE = 8

#: a target's run into the goal, built only for the target a search ends at
LazyRun = Callable[[], Run]


@lru_cache(maxsize=8)
def _short_lattice(cfg: HybridAStarConfig) -> Lattice:
    return Lattice.build(cfg, step=cfg.escape_step)


def offers_escapes(cfg: HybridAStarConfig) -> bool:
    """Whether ``cfg`` searches use escape targets (reversing only: a run drives both ways)."""
    return cfg.allow_reverse and cfg.escape_targets > 0


def escape_targets(
    g: FloatArray, cfg: HybridAStarConfig, world: CollisionWorld, full: Lattice,
    coll: KernelArgs,
) -> tuple[FloatArray, list[LazyRun]]:
    """Up to ``cfg.escape_targets`` open poses near goal ``g`` and each one's run into it.

    Returns ``(targets (K, 3), runs)``; empty when :func:`offers_escapes` is false or no
    open pose is within reach. Each run is built when called.
    """
    if not offers_escapes(cfg):
        return np.zeros((0, 3)), []
    short = _short_lattice(cfg)
    keyp = (1.0 / ESCAPE_XY_RESOLUTION,
            math.ceil(world.workspace.height / ESCAPE_XY_RESOLUTION) + 3, ESCAPE_YAW_BINS)
    pose, parent, prim, found = EK.escape_search(
        np.ascontiguousarray(g), short.prims, full.prims, coll, keyp, ESCAPE_MAX_NODES,
        cfg.escape_targets, min(ESCAPE_MIN_FREE, full.prims.shape[0]))
    runs: list[LazyRun] = [partial(_run_into_goal, int(i), pose, parent, prim, short)
                           for i in found]
    return np.ascontiguousarray(pose[found]), runs


def in_pocket(g: FloatArray, full: Lattice, coll: KernelArgs) -> bool:
    """Whether no main primitive is free from goal ``g``.

    Such a goal gets its escape targets from the start: the search cannot leave it by
    expanding, and ``escape_after`` expansions would be spent in vain.
    """
    return bool(EK.n_free(g[0], g[1], g[2], full.prims, 1, coll) == 0)


def _run_into_goal(i: int, pose: FloatArray, parent: np.ndarray, prim: np.ndarray,
                   short: Lattice) -> Run:
    """The car's motion from node ``i`` back along the search's moves into the goal.

    The search moved from a parent to each node by short primitive ``p`` in direction
    ``d``; the car drives each arc the other way (``-d``), from the node to its parent.
    """
    chain = [i]  # node i, then its ancestors below the goal (node 0)
    while parent[chain[-1]] > 0:
        chain.append(int(parent[chain[-1]]))
    idx = np.array(chain)
    ups = pose[parent[idx]]
    samples = short.chain_samples(ups, prim[idx]).reshape(len(idx), -1, 3)
    arcs = np.concatenate([ups[:, None, :], samples], axis=1)[:, ::-1]  # node -> parent
    poses = np.vstack([pose[i][None, :], arcs[:, 1:].reshape(-1, 3)])
    d = np.repeat(-short.directions[prim[idx]], samples.shape[1]).astype(np.int8)
    return poses, np.append(d, d[-1]), short.step * len(idx)
