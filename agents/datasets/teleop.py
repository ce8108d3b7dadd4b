"""Human demonstrations: drive the car from the keyboard or a joystick, record to Minari.

The env runs in ``human`` render mode (a pygame window, drawn by ``relopush_gym.rendering.render``);
this module reads the input events of that window. Keys: arrow keys or WASD (up/W forward,
down/S reverse, left/A and right/D steer), space stops, Escape or closing the window ends
the session, Enter ends the episode. A joystick, when pygame finds one, drives with its
left stick (axis 1 throttle, axis 0 steering). Episodes are stored like the expert's, with
``source`` = ``human`` in their metadata.

Events come from an :class:`EventSource`, pygame's queue by default; tests script one.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

import relopush_gym  # noqa: F401  (registers the env ids)
from agents.datasets.metadata import dataset_metadata, flat_metadata, package_versions
from agents.datasets.recorder import RecordEpisode
from agents.datasets.shards import DatasetLayout, ShardWriter

__all__ = ["EventSource", "PygameEvents", "TeleopControls", "record_teleop"]


class EventSource(Protocol):
    """Where input events come from (pygame's queue, or a script in tests)."""

    def poll(self, step: int) -> Iterable[Any]:
        """The pygame events that arrived before env step ``step``."""
        ...


class PygameEvents:
    """pygame's event queue (of the env's human-mode window)."""

    def poll(self, step: int) -> Iterable[Any]:
        """Drain the queue."""
        import pygame

        return pygame.event.get()


@dataclass(slots=True)
class TeleopControls:
    """Turns key and joystick events into a normalised ``[speed, steer]`` action.

    Attributes:
        speed: Normalised speed while a drive key is held (0.4 = 0.4 m/s at 1 m/s max).
        steer: Normalised steering while a steer key is held.
        held: Drive keys currently held.
        quit: Escape or the window was closed.
        end_episode: Enter was pressed.
    """

    speed: float = 0.4
    steer: float = 1.0
    held: set[str] = field(default_factory=set)
    quit: bool = False
    end_episode: bool = False
    _axes: tuple[float, float] | None = None

    def handle(self, events: Iterable[Any]) -> None:
        """Update the held keys, joystick axes and flags from pygame events."""
        import pygame

        names = {pygame.K_UP: "up", pygame.K_w: "up", pygame.K_DOWN: "down",
                 pygame.K_s: "down", pygame.K_LEFT: "left", pygame.K_a: "left",
                 pygame.K_RIGHT: "right", pygame.K_d: "right"}
        for ev in events:
            if ev.type == pygame.QUIT or (ev.type == pygame.KEYDOWN
                                          and ev.key == pygame.K_ESCAPE):
                self.quit = True
            elif ev.type == pygame.KEYDOWN and ev.key == pygame.K_RETURN:
                self.end_episode = True
            elif ev.type == pygame.KEYDOWN and ev.key == pygame.K_SPACE:
                self.held.clear()
            elif ev.type in (pygame.KEYDOWN, pygame.KEYUP) and ev.key in names:
                (self.held.add if ev.type == pygame.KEYDOWN else self.held.discard)(names[ev.key])
            elif ev.type == pygame.JOYAXISMOTION and ev.axis in (0, 1):
                x, y = self._axes or (0.0, 0.0)
                self._axes = (float(ev.value), y) if ev.axis == 0 else (x, float(ev.value))

    def action(self) -> np.ndarray:
        """The action for the current input state (keys win over the stick)."""
        h = self.held
        drive = float("up" in h) - float("down" in h)
        turn = float("left" in h) - float("right" in h)
        if not h and self._axes is not None:
            drive, turn = -self._axes[1], -self._axes[0]
        return np.array([self.speed * drive, self.steer * turn], dtype=np.float32)


def _open_joysticks() -> list[Any]:
    import pygame

    pygame.joystick.init()
    return [pygame.joystick.Joystick(i) for i in range(pygame.joystick.get_count())]


def _episode(env: RecordEpisode, events: EventSource, controls: TeleopControls,
             seed: int, max_steps: int) -> bool:
    """One teleoperated episode; returns whether the env reported success."""
    env.reset(seed=seed)
    env.render()
    controls.end_episode = False
    info: dict[str, Any] = {}
    for step in range(max_steps):
        controls.handle(events.poll(step))
        if controls.quit or controls.end_episode:
            break
        _, _, terminated, truncated, info = env.step(controls.action())
        if terminated or truncated:
            break
    return bool(info.get("is_success", False))


def record_teleop(env_id: str, root: str, dataset_id: str, episodes: int = 1, seed: int = 0,
                  env_kwargs: dict[str, Any] | None = None, events: EventSource | None = None,
                  max_steps: int = 9000, operator: str = "human",
                  on_episode: Callable[[dict[str, Any]], None] | None = None) -> DatasetLayout:
    """Teleoperate up to ``episodes`` episodes in ``human`` render mode and store them.

    Episodes without a single step (quit at once) are not stored. Returns the layout; merge
    with :func:`agents.datasets.shards.merge_shards`.
    """
    inner = gym.make(env_id, render_mode="human", **(env_kwargs or {}))
    env, layout = RecordEpisode(inner), DatasetLayout(Path(root), dataset_id)
    meta = dataset_metadata("human", f"human teleoperation in {env_id}")
    assert inner.spec is not None
    writer = ShardWriter(layout, inner.spec, env.observation_space, env.action_space, meta)
    source, controls = events or PygameEvents(), TeleopControls()
    sticks = _open_joysticks()
    start = 1 + max(layout.finished(), default=-1)
    try:
        for k in range(episodes):
            success = _episode(env, source, controls, seed + start + k, max_steps)
            if env.n_steps:
                md = {"episode_index": start + k, "seed": seed + start + k, "env_id": env_id,
                      "source": "human", "policy": "human", "operator": operator,
                      "success": success, "failed": not success, "joysticks": len(sticks),
                      "versions": package_versions()}
                writer.write(start + k, env.buffer(seed + start + k, cut=True),
                             flat_metadata(md))
                if on_episode is not None:
                    on_episode(md)
            if controls.quit:
                break
    finally:
        env.close()
    return layout
