"""Lazy package exports (PEP 562): a package names its main objects without importing them.

``import planners`` or ``import agents.rl`` then stays cheap (no numba, torch or Minari until a
name is used), and every package's ``__init__`` builds its ``__getattr__`` the same way.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, exports: dict[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``package`` that imports ``exports[name]`` on first use.

    Args:
        package: The package's ``__name__`` (for the error message).
        exports: Public name -> the module that defines it.
    """
    def __getattr__(name: str) -> Any:
        if name in exports:
            return getattr(importlib.import_module(exports[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
