"""Top-down rendering with pygame (the only pygame user; imported lazily on first draw).

World metres map to pixels at ``scale`` px/m with y pointing up on screen. Frames are drawn
on an offscreen surface and read back with ``pygame.image.tobytes`` (about 4x faster than
``surfarray.array3d``). ``human`` mode blits the same surface to a window.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from relopush_gym.geometry import rect_corners
from relopush_gym.sim.state import WorldState
from relopush_gym.specs import CarSpec, Workspace

Colour = tuple[int, int, int]
Overlay = tuple[np.ndarray, Colour]


@dataclass(frozen=True, slots=True)
class Palette:
    """Colours (RGB) of the drawn items."""

    floor: Colour = (236, 236, 230)
    wall: Colour = (70, 70, 70)
    goal: Colour = (40, 160, 70)
    box: Colour = (196, 142, 84)
    box_edge: Colour = (110, 70, 30)
    car: Colour = (60, 100, 200)
    bumper: Colour = (200, 40, 40)
    overlay: Colour = (230, 120, 0)
    #: One colour per box-goal pair (box i filled, goal i outlined), cycled beyond nine.
    pairs: tuple[Colour, ...] = ((255, 127, 14), (44, 160, 44), (148, 103, 189), (23, 190, 207),
                                 (227, 119, 194), (188, 189, 34), (140, 86, 75),
                                 (255, 215, 0), (0, 128, 128))

    def pair(self, i: int) -> Colour:
        """The colour of box i and its goal."""
        return self.pairs[i % len(self.pairs)]


def crop_around(frame: np.ndarray, centre: np.ndarray, side: float, scale: float,
                height: float, fill: Colour) -> np.ndarray:
    """A ``side`` [m] square window of ``frame`` centred on world point ``centre`` [m].

    Outside the room the window shows ``fill`` (the walls' colour).

    Args:
        frame: ``(H, W, 3)`` image of the room at ``scale`` px/m, y up on screen.
        centre: World ``(x, y)`` [m].
        side: Window side [m].
        scale: Pixels per metre.
        height: Room height [m] (the image's y flip).
        fill: RGB of the padding.
    """
    n = max(1, round(side * scale))
    cx, cy = round(float(centre[0]) * scale), round((height - float(centre[1])) * scale)
    x0, y0 = cx - n // 2, cy - n // 2
    out = np.empty((n, n, 3), dtype=np.uint8)
    out[:] = fill
    h, w = frame.shape[:2]
    sx0, sy0, sx1, sy1 = max(x0, 0), max(y0, 0), min(x0 + n, w), min(y0 + n, h)
    if sx0 < sx1 and sy0 < sy1:
        out[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0] = frame[sy0:sy1, sx0:sx1]
    return out


def normalize_overlays(
    paths: Sequence[np.ndarray | tuple[np.ndarray, Colour]], default: Colour
) -> list[Overlay]:
    """Validate overlay paths: ``(N, 2)`` or ``(N, 3)`` finite arrays, optional RGB colour.

    Raises:
        ValueError: A path with the wrong shape, non-finite values or a bad colour.
    """
    out = []
    for k, item in enumerate(paths):
        arr, colour = (item if isinstance(item, tuple) else (item, default))
        try:
            pts = np.asarray(arr, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"overlay {k}: not a numeric array") from None
        if pts.ndim != 2 or pts.shape[1] not in (2, 3) or not np.isfinite(pts).all():
            raise ValueError(f"overlay {k}: expected a finite (N, 2) or (N, 3) array, "
                             f"got shape {pts.shape}")
        try:
            rgb = tuple(int(c) for c in colour)
        except (TypeError, ValueError):
            rgb = ()
        if len(rgb) != 3 or not all(0 <= c <= 255 for c in rgb):
            raise ValueError(f"overlay {k}: colour must be 3 ints in 0..255, got {colour!r}")
        out.append((pts[:, :2].copy(), (rgb[0], rgb[1], rgb[2])))
    return out


class Renderer:
    """Draws a :class:`WorldState` with its goals and overlays.

    Args:
        workspace: The walled rectangle.
        car: Car geometry (body and bumper).
        box_size: Cube side [m].
        scale: Pixels per metre.
        palette: Colours.
    """

    def __init__(self, workspace: Workspace, car: CarSpec, box_size: float, scale: float,
                 palette: Palette | None = None) -> None:
        self.workspace, self.car, self.box_size, self.scale = workspace, car, box_size, scale
        self.palette = palette or Palette()
        self.size = (round(workspace.width * scale), round(workspace.height * scale))
        self._pg: Any = None
        self._surface: Any = None
        self._window: Any = None
        self._clock: Any = None

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.update(_pg=None, _surface=None, _window=None, _clock=None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def _ensure(self) -> None:
        if self._pg is None:
            import pygame

            self._pg = pygame
            self._surface = pygame.Surface(self.size)

    def _px(self, xy: np.ndarray) -> list[list[float]]:
        """World points ``(..., 2)`` [m] to pixel coordinates (nested lists for pygame)."""
        px = np.empty_like(xy, dtype=np.float64)
        px[..., 0] = xy[..., 0] * self.scale
        px[..., 1] = (self.workspace.height - xy[..., 1]) * self.scale
        out: list[list[float]] = px.tolist()
        return out

    def _polygons(self, state: WorldState, goals: np.ndarray) -> list[list[float]]:
        """Pixel corners of every goal, every box, the car body and the bumper, in one pass."""
        c, h, n = self.car, self.box_size / 2.0, len(goals)
        square = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
        body = rect_corners(np.zeros(3), c.front, c.back, c.half_width)[0]
        bumper = rect_corners(np.zeros(3), c.front, -(c.front - 0.02), c.half_width)[0]
        local = np.concatenate([np.broadcast_to(square, (2 * n, 4, 2)), body[None], bumper[None]])
        poses = np.concatenate([goals.reshape(-1, 3), state.boxes, np.tile(state.robot, (2, 1))])
        cos, sin = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
        world = np.stack([poses[:, 0:1] + cos * local[..., 0] - sin * local[..., 1],
                          poses[:, 1:2] + sin * local[..., 0] + cos * local[..., 1]], axis=-1)
        return self._px(world)

    def draw(self, state: WorldState, goals: np.ndarray, overlays: Sequence[Overlay] = (),
             target: np.ndarray | None = None) -> None:
        """Draw one frame onto the offscreen surface.

        Box i is filled and its goal outlined in ``palette.pair(i)``; ``target`` (a rear-axle
        pose) is drawn as a car outline in the goal colour.
        """
        self._ensure()
        pg, surf, pal = self._pg, self._surface, self.palette
        surf.fill(pal.floor)
        line = max(1, round(self.scale * 0.01))
        polys, n = self._polygons(state, goals), len(goals)
        polygon = pg.draw.polygon
        for i, pts in enumerate(polys[:n]):
            polygon(surf, pal.pair(i), pts, max(line, 2))
        for i, pts in enumerate(polys[n:2 * n]):
            polygon(surf, pal.pair(i), pts)
            polygon(surf, pal.box_edge, pts, 1)
        if target is not None:
            c = self.car
            outline = rect_corners(np.asarray(target), c.front, c.back, c.half_width)[0]
            polygon(surf, pal.goal, self._px(outline), max(line, 2))
        polygon(surf, pal.car, polys[-2])
        polygon(surf, pal.bumper, polys[-1])
        for path, colour in overlays:
            if len(path) >= 2:
                pg.draw.lines(surf, colour, False, self._px(path), max(1, line // 2 + 1))
        pg.draw.rect(surf, pal.wall, surf.get_rect(), max(2, line))

    def rgb(self) -> np.ndarray:
        """The last drawn frame as a new ``(H, W, 3)`` uint8 array."""
        self._ensure()
        raw = self._pg.image.tobytes(self._surface, "RGB")
        w, h = self.size
        return np.frombuffer(raw, dtype=np.uint8).reshape(h, w, 3).copy()

    def show(self, fps: float) -> None:
        """Blit the last frame to a window (``human`` mode), at most ``fps`` frames/s."""
        self._ensure()
        pg = self._pg
        if self._window is None:
            pg.display.init()
            self._window = pg.display.set_mode(self.size)
            self._clock = pg.time.Clock()
        pg.event.pump()
        self._window.blit(self._surface, (0, 0))
        pg.display.flip()
        self._clock.tick(fps)

    def close(self) -> None:
        """Close the window, if any; the renderer can be used again afterwards."""
        if self._window is not None:
            self._pg.display.quit()
        self._window = self._clock = None
        self._surface = None
        self._pg = None
