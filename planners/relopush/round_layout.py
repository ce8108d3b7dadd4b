"""Index patterns of a round's PT graph: candidate edge pairs, vertex owners and goal flags.

They depend only on the number and set of remaining boxes, so they are built once and shared
read-only by every round (of every plan) with the same boxes left.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

IntArray = NDArray[np.int64]


@lru_cache(maxsize=16)
def edge_pairs(m: int) -> tuple[IntArray, IntArray]:
    """``(src, dst)`` vertex indices of the candidate edges of a round with ``m`` boxes."""
    r = np.arange(m)
    ra, rb = np.meshgrid(r, r, indexing="ij")
    pairs = np.column_stack([ra.ravel(), rb.ravel()])
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    k = np.arange(4)
    ki, kj = [a.ravel() for a in np.meshgrid(k, k, indexing="ij")]
    src_bb = (4 * pairs[:, :1] + ki[None]).ravel()
    dst_bb = (4 * pairs[:, 1:] + kj[None]).ravel()
    ga, gb = [a.ravel() for a in np.meshgrid(r, r, indexing="ij")]
    src_bg = (4 * ga[:, None] + ki[None]).ravel()
    dst_bg = (4 * m + 4 * gb[:, None] + kj[None]).ravel()
    src = np.concatenate([src_bb, src_bg]).astype(np.int64)
    dst = np.concatenate([dst_bb, dst_bg]).astype(np.int64)
    src.setflags(write=False)
    dst.setflags(write=False)
    return src, dst


@lru_cache(maxsize=256)
def round_layout(remaining: tuple[int, ...]) -> tuple[IntArray, IntArray, NDArray[np.bool_]]:
    """``(goal side rows, owner, is_goal)`` of a round over ``remaining`` (read-only).

    Rounds of a plan, and of other plans, revisit the same few sets of remaining boxes.
    """
    rem = np.array(remaining, dtype=np.int64)
    rows = (4 * rem[:, None] + np.arange(4)[None]).ravel()
    owner = np.tile(np.repeat(rem, 4), 2).astype(np.int64)
    is_goal = np.repeat([False, True], 4 * len(rem))
    for a in (rows, owner, is_goal):
        a.setflags(write=False)
    return rows, owner, is_goal
