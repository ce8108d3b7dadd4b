"""The one range check every frozen spec and config uses in ``__post_init__``."""

from __future__ import annotations

import math
from collections.abc import Iterable


def require_finite(obj: object, names: Iterable[str], *, strict: bool = True,
                   error: type[ValueError] = ValueError) -> None:
    """Raise ``error`` unless every field in ``names`` is a finite number > 0 (>= 0 if not strict).

    The message names the class and field, e.g. ``CarSpec.wheelbase must be finite and > 0,
    got 0.0``, so a bad value is found without reading a traceback.
    """
    op = "> 0" if strict else ">= 0"
    for name in names:
        value = getattr(obj, name)
        is_number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not (is_number and math.isfinite(value) and (value > 0 if strict else value >= 0)):
            raise error(f"{type(obj).__name__}.{name} must be finite and {op}, got {value!r}")
