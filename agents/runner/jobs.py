"""Jobs: what one unit of work is, and the stable key that ``--resume`` matches on."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any


@dataclass(frozen=True, slots=True)
class InstanceRef:
    """An instance file as a record names it.

    Attributes:
        name: What the user passed (``m3`` or a path), for tables.
        path: The resolved absolute path.
        sha256: Hex digest of the file's bytes (jobs match on it, not on the path).
        n_lines: Instances in the file.
    """

    name: str
    path: str
    sha256: str
    n_lines: int

    def to_json(self, index: int) -> dict[str, Any]:
        """The record's ``instance`` object for line ``index``."""
        return {"file": self.name, "path": self.path, "sha256": self.sha256, "index": index}


@lru_cache(maxsize=64)
def instance_ref(name: str) -> InstanceRef:
    """Resolve ``name`` (a path, or ``m2`` .. ``m8`` for the bundled paper files).

    Raises:
        FileNotFoundError: No such file (and not a bundled name).
        ValueError: The file is not a regular file, does not parse, or holds no instance.
    """
    from relopush_gym.tasks.instances import load_instances, resolve_instance_file

    path = resolve_instance_file(name)
    data = path.read_bytes()
    n = len(load_instances(path))
    if n == 0:
        raise ValueError(f"instance file {name!r} holds no instance")
    return InstanceRef(name, str(path.resolve()), hashlib.sha256(data).hexdigest(), n)


@dataclass(frozen=True)
class Job:
    """One unit of work for the runner.

    Attributes:
        kind: Task kind in the registry (``plan``, ``episode``, ``train``, ...).
        settings: JSON-able settings; every one goes into the record and the key.
        index: Instance line, episode or trial number.
        seed: Seed of the job, or None.
        instance: The instance file (line ``index``), or None.
        payload: Object handed to the task as is (e.g. an ``EvalSpec``); not in the key,
            so ``settings`` must describe it.
    """

    kind: str
    settings: dict[str, Any]
    index: int = 0
    seed: int | None = None
    instance: InstanceRef | None = None
    payload: Any = field(default=None, compare=False)

    @property
    def key(self) -> str:
        """Stable id of the job: kind, settings, index, seed and the instance file's hash."""
        ident = {"kind": self.kind, "settings": self.settings, "index": self.index,
                 "seed": self.seed, "instance": self.instance and self.instance.sha256}
        text = json.dumps(ident, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:20]

    def describe(self) -> dict[str, Any]:
        """The job part of a record."""
        return {"kind": self.kind, "key": self.key, "index": self.index, "seed": self.seed,
                "instance": None if self.instance is None
                else self.instance.to_json(self.index),
                "settings": self.settings}


def jsonable(value: Any) -> Any:
    """``value`` with tuples as lists and unknown objects as strings (for settings)."""
    return json.loads(json.dumps(value, default=str))
