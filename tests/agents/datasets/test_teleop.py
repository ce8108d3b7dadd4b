"""Teleoperation, headless: scripted key events drive the car and are recorded as human."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import minari
import numpy as np
import pytest

from agents.datasets.replay import episode_metadata
from agents.datasets.shards import merge_shards
from agents.datasets.teleop import TeleopControls, record_teleop

pygame = pytest.importorskip("pygame")


class ScriptedKeys:
    """Posts key events into pygame's queue at given steps, then drains the queue."""

    def __init__(self, script: dict[int, list[tuple[int, int]]]) -> None:
        self.script = script

    def poll(self, step: int) -> list[Any]:
        for kind, key in self.script.get(step, []):
            pygame.event.post(pygame.event.Event(kind, key=key))
        return pygame.event.get()


def test_keys_map_to_actions() -> None:
    pygame.display.init()
    c = TeleopControls()
    c.handle([pygame.event.Event(pygame.KEYDOWN, key=pygame.K_UP),
              pygame.event.Event(pygame.KEYDOWN, key=pygame.K_a)])
    np.testing.assert_allclose(c.action(), [0.4, 1.0])
    c.handle([pygame.event.Event(pygame.KEYUP, key=pygame.K_a),
              pygame.event.Event(pygame.KEYDOWN, key=pygame.K_s),
              pygame.event.Event(pygame.KEYUP, key=pygame.K_UP)])
    np.testing.assert_allclose(c.action(), [-0.4, 0.0])
    c.handle([pygame.event.Event(pygame.KEYDOWN, key=pygame.K_SPACE)])
    np.testing.assert_allclose(c.action(), [0.0, 0.0])


def test_scripted_teleop_is_recorded_as_human(tmp_path: Path) -> None:
    assert os.environ.get("SDL_VIDEODRIVER") == "dummy"
    down, up = pygame.KEYDOWN, pygame.KEYUP
    script = {0: [(down, pygame.K_UP)], 8: [(down, pygame.K_LEFT)], 14: [(up, pygame.K_UP)],
              20: [(down, pygame.K_RETURN)],  # end of episode 0
              21: [(down, pygame.K_DOWN)], 27: [(down, pygame.K_ESCAPE)]}
    layout = record_teleop("ReloPush-Random-v0", str(tmp_path), "relopush/random1/human-v0",
                           episodes=5, env_kwargs={"n_boxes": 1},
                           events=_Stepped(ScriptedKeys(script)), max_steps=50)
    assert layout.finished() == [0, 1]
    ds = merge_shards(layout)
    assert isinstance(ds, minari.MinariDataset) and ds.total_episodes == 2
    first = ds[0]
    assert len(first.actions) == 20
    np.testing.assert_allclose(first.actions[0], [0.4, 0.0])
    np.testing.assert_allclose(first.actions[10], [0.4, 1.0])
    np.testing.assert_allclose(first.actions[15], [0.0, 1.0])
    assert first.observations[-1][0] != first.observations[0][0]  # the car moved
    md = episode_metadata(ds, 0)
    assert md["source"] == "human" and md["policy"] == "human"
    assert ds.storage.metadata["algorithm_name"] == "human"


class _Stepped:
    """Numbers the polls across episodes (the recorder restarts its step count)."""

    def __init__(self, inner: ScriptedKeys) -> None:
        self.inner, self.n = inner, 0

    def poll(self, step: int) -> list[Any]:
        events = self.inner.poll(self.n)
        self.n += 1
        return events
