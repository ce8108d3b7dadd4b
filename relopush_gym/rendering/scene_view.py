"""What an env shows: its renderers (one per purpose), the overlays and the pixel observation.

The env owns the world and asks :class:`SceneView` for frames: ``"render"`` (``render()``,
with overlays, at ``render_scale``) and ``"pixels"`` (the observation, without overlays, at
``pixel_scale``, optionally cropped around the car). Drawing itself is :mod:`.render`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from relopush_gym.envs.config import EnvConfig
from relopush_gym.envs.observation import proprio
from relopush_gym.rendering.render import (
    Colour,
    Overlay,
    Palette,
    Renderer,
    crop_around,
    normalize_overlays,
)
from relopush_gym.sim.state import WorldState


class SceneView:
    """Lazily created renderers and the overlay paths of one env.

    Args:
        config: The env's config (workspace, car, box, scales, pixel options).
    """

    def __init__(self, config: EnvConfig) -> None:
        self.config = config
        self.overlays: list[Overlay] = []
        self._renderers: dict[str, Renderer] = {}

    def set_overlays(self, paths: Sequence[np.ndarray | tuple[np.ndarray, Colour]]) -> None:
        """Replace the overlays (validated first: a malformed path changes nothing)."""
        self.overlays = normalize_overlays(paths, Palette().overlay)

    def frame(self, key: str, state: WorldState, goals: np.ndarray,
              target: np.ndarray | None) -> np.ndarray:
        """An ``(H, W, 3)`` uint8 frame for ``key`` (``"render"`` or ``"pixels"``).

        Args:
            key: ``"render"`` draws the overlays at ``render_scale``; ``"pixels"`` draws none,
                at ``pixel_scale`` [px/m].
            state: The world to draw.
            goals: ``(N, 3)`` goal poses.
            target: A car pose to outline (Reach), or None.
        """
        render = key == "render"
        scale = self.config.render_scale if render else self.config.pixel_scale
        r = self._renderer(key, scale)
        r.draw(state, goals, self.overlays if render else (), target=target)
        return r.rgb()

    def pixels(self, state: WorldState, goals: np.ndarray, target: np.ndarray | None) -> Any:
        """The ``"pixels"`` observation: a frame, cropped and with proprioception if asked."""
        cfg = self.config
        frame = self.frame("pixels", state, goals, target)
        if cfg.pixel_crop > 0.0:
            frame = crop_around(frame, state.robot[:2], cfg.pixel_crop, cfg.pixel_scale,
                                cfg.workspace_height, Palette().wall)
        if cfg.pixel_proprio:
            return {"pixels": frame, "proprio": proprio(state, cfg)}
        return frame

    def show(self, state: WorldState, goals: np.ndarray, target: np.ndarray | None,
             fps: float) -> None:
        """Draw the ``"render"`` frame to the window (``human`` mode) at ``fps``."""
        self.frame("render", state, goals, target)
        self._renderers["render"].show(fps)

    def close(self) -> None:
        """Release every renderer (safe to call twice)."""
        for r in self._renderers.values():
            r.close()
        self._renderers = {}

    def _renderer(self, key: str, scale: float) -> Renderer:
        if key not in self._renderers:
            cfg = self.config
            self._renderers[key] = Renderer(cfg.workspace, cfg.car, cfg.box_spec.size, scale)
        return self._renderers[key]
