"""relopush_gym: a 2D pymunk push world for multi-object rearrangement with a car."""

from __future__ import annotations

__version__ = "0.1.0"
