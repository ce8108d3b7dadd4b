"""What is stored beside the data: per-episode metadata and the dataset's own.

Minari keeps episode metadata as HDF5 attributes (numbers, strings, bools and numeric arrays;
``"a/b"`` keys come back as nested dicts). :func:`flat_metadata` turns our values into those:
``None`` is dropped, tuples of numbers become arrays, anything else (lists of strings, dicts)
is nested with ``/`` or stored as JSON text.
"""

from __future__ import annotations

import functools
import json
import platform
from importlib import metadata as importlib_metadata
from typing import Any

import numpy as np

__all__ = ["DATASET_SOURCES", "dataset_metadata", "flat_metadata", "package_versions",
           "requirements"]

#: Who produced the actions of an episode: the planner expert, a person at the keyboard, or
#: the learner in a DAgger round (whose stored actions are the expert's labels).
DATASET_SOURCES = ("expert", "human", "dagger")

_PACKAGES = ("relopush", "numpy", "gymnasium", "pymunk", "pygame", "minari", "h5py",
             "numba", "stable-baselines3", "torch")


@functools.lru_cache(maxsize=1)
def package_versions() -> dict[str, str]:
    """Installed versions of the packages that shape the data ("" for a missing one)."""
    out: dict[str, str] = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            out[name] = ""
    return out


def requirements() -> list[str]:
    """pip-style pins of the packages needed to load the env and replay the data."""
    v = package_versions()
    return [f"{n}=={v[n]}" for n in ("gymnasium", "pymunk", "numpy") if v.get(n)]


def _leaf(value: Any) -> Any:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, float, str, np.integer, np.floating)):
        return value
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        return value
    if isinstance(value, (tuple, list)) and all(
            isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
            for v in value):
        return np.asarray(value, dtype=np.float64)
    return json.dumps(value)


def flat_metadata(values: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """HDF5-attribute-safe metadata: nested dicts flattened to ``a/b`` keys, None dropped."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if value is None:
            continue
        if isinstance(value, dict):
            out.update(flat_metadata(value, f"{name}/"))
        else:
            out[name] = _leaf(value)
    return out


def dataset_metadata(source: str, description: str, code_permalink: str | None = None,
                     author: str = "relopush") -> dict[str, Any]:
    """Dataset-level metadata fields Minari recommends (author, algorithm, description, ...).

    Raises:
        ValueError: ``source`` is not one of :data:`DATASET_SOURCES`.
    """
    if source not in DATASET_SOURCES:
        raise ValueError(f"dataset source must be one of {DATASET_SOURCES}, got {source!r}")
    md: dict[str, Any] = {"algorithm_name": source, "author": {author},
                          "author_email": {"relopush@users.noreply.github.com"},
                          "description": description, "requirements": requirements(),
                          "relopush_source": source,
                          "relopush_versions": json.dumps(package_versions())}
    if code_permalink:
        md["code_permalink"] = code_permalink
    return md
