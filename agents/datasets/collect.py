"""Expert demonstrations: run the ReloPush expert episode by episode into shards.

Episode ``k`` is reset with seed ``seed + k`` (and plays instance line ``k`` when an instance
file is given), so a collection is reproducible and resumable episode by episode. Every
episode is kept, failed ones included (``success`` false in its metadata). Workers are
processes (``ProcessPoolExecutor``), each writing its own shards.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import relopush_gym  # noqa: F401  (registers the env ids)
from agents.datasets.metadata import dataset_metadata, flat_metadata, package_versions
from agents.datasets.noise import ActionNoise, NoiseConfig
from agents.datasets.recorder import RecordEpisode
from agents.datasets.shards import DatasetLayout, ShardWriter, merge_shards
from agents.evaluation import run_episode
from agents.expert import ExpertConfig, ReloPushExpert, execution_planner
from agents.expert.config import expert_for_env
from relopush_gym.envs.state_source import EnvStateSource

__all__ = ["CollectSpec", "collect", "collect_episode", "merge"]


@dataclass(frozen=True, slots=True)
class CollectSpec:
    """One collection job, picklable for worker processes.

    Attributes:
        env_id: Registered env id.
        n_episodes: Episodes 0 .. n-1.
        dataset_id: Minari id, e.g. ``relopush/m3/expert-v0``.
        root: Minari datasets root (``MINARI_DATASETS_PATH``).
        seed: Episode k resets with ``seed + k``.
        instances: Instance file (episode k plays line k) or None for the env's layouts.
        planner: Planner name of the expert.
        expert: Expert settings.
        env_kwargs: ``gym.make`` keyword arguments (e.g. ``obs_mode``), JSON-able.
        jpeg_encoding: JPEG-encode pixel observations.
        code_permalink: Link to the code version, stored in the dataset metadata.
        noise: DART noise on the executed action (:mod:`agents.datasets.noise`); with it the
            stored actions are the expert's clean labels and ``infos["executed_action"]``
            what the car was given.
    """

    env_id: str
    n_episodes: int
    dataset_id: str
    root: str
    seed: int = 0
    instances: str | None = None
    planner: str = "relopush"
    expert: ExpertConfig = field(default_factory=ExpertConfig)
    env_kwargs: tuple[tuple[str, Any], ...] = ()
    jpeg_encoding: bool = True
    code_permalink: str | None = None
    noise: NoiseConfig = field(default_factory=NoiseConfig)

    def __post_init__(self) -> None:
        if self.n_episodes < 1:
            raise ValueError(f"CollectSpec.n_episodes must be >= 1, got {self.n_episodes}")
        DatasetLayout(Path(self.root), self.dataset_id)  # validates the id

    @property
    def layout(self) -> DatasetLayout:
        """Where the dataset and its shards live."""
        return DatasetLayout(Path(self.root), self.dataset_id)

    def metadata(self) -> dict[str, Any]:
        """Dataset-level metadata."""
        noise = (f"; executed actions perturbed by {asdict(self.noise)} (DART), stored "
                 "actions are the expert's clean labels, infos/executed_action what ran"
                 if self.noise.active else "")
        md = dataset_metadata("expert", f"ReloPush expert ({self.planner}) demonstrations in "
                              f"{self.env_id} {dict(self.env_kwargs)}{noise}",
                              self.code_permalink)
        return md | {"action_noise": json.dumps(asdict(self.noise))}


@functools.lru_cache(maxsize=4)
def _instance_lines(path: str) -> tuple[str, ...]:
    from relopush_gym.tasks.instances import dump_line, load_instances

    return tuple(dump_line(s) for s in load_instances(path))


def instance_options(instances: str | None, k: int) -> tuple[dict[str, Any] | None, str]:
    """Reset options and instance line for episode ``k`` (line ``k`` of the file)."""
    if instances is None:
        return None, ""
    from relopush_gym.tasks.instances import parse_line

    lines = _instance_lines(instances)
    if k >= len(lines):
        raise ValueError(f"episode {k} needs line {k} of {instances}, which has "
                         f"{len(lines)} instances")
    return {"scenario": parse_line(lines[k])}, lines[k]


def episode_record(spec: CollectSpec, k: int, env: gym.Env, line: str,
                   metrics: dict[str, Any], ended_by: str) -> dict[str, Any]:
    """The per-episode metadata (JSON-able; flattened for HDF5 when stored)."""
    from relopush_gym.tasks.instances import dump_line

    return {"episode_index": k, "seed": spec.seed + k, "env_id": spec.env_id,
            "env_kwargs": json.dumps(dict(spec.env_kwargs)), "source": "expert",
            "policy": "expert", "planner": spec.planner,
            "expert_config": json.dumps(asdict(spec.expert)),
            "scenario": dump_line(env.unwrapped.scenario),  # type: ignore[attr-defined]
            "instance": line, "instances_file": spec.instances or "",
            "success": bool(metrics["success"]), "failed": not metrics["success"],
            "ended_by": ended_by, "versions": package_versions(), "metrics": metrics,
            "action_noise": asdict(spec.noise),
            "actions": "expert_labels" if spec.noise.active else "executed"}


def collect_episode(spec: CollectSpec, k: int) -> dict[str, Any]:
    """Run episode ``k`` with the expert and store it as a shard; returns its metadata."""
    inner = gym.make(spec.env_id, **dict(spec.env_kwargs))
    # The recorder stores what the expert asked for; the noise wrapper below it executes
    # the perturbed action (DART), so labels stay clean.
    env = RecordEpisode(ActionNoise(inner, spec.noise, spec.seed) if spec.noise.active
                        else inner)
    try:
        # As the evaluation harness builds it: the env's goal tolerance and actuation model.
        tolerance = EnvStateSource(env).goal_tolerance
        expert = ReloPushExpert(env, execution_planner(spec.planner, spec.expert, tolerance),
                                expert_for_env(spec.expert, env))
        options, line = instance_options(spec.instances, k)
        trace = run_episode(env, expert, spec.seed + k, options, episode=k)
        if env.n_steps == 0:  # the expert gave up before moving: store one stop step
            env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        term, trunc = env.terminations[-1], env.truncations[-1]
        ended_by = "terminated" if term else "truncated" if trunc else (
            "expert_gave_up" if expert.failed else "expert_finished")
        record = episode_record(spec, k, env, line, trace.metrics.to_json(), ended_by)
        # The spec of the env as made (the recorder is not part of it: Minari re-makes it).
        writer = ShardWriter(spec.layout, inner.spec, env.observation_space,  # type: ignore[arg-type]
                             env.action_space, spec.metadata(), spec.jpeg_encoding)
        writer.write(k, env.buffer(spec.seed + k, cut=True), flat_metadata(record))
        return record
    finally:
        env.close()


def collect(spec: CollectSpec, workers: int = 1, resume: bool = False
            ) -> Iterator[dict[str, Any]]:
    """Collect the episodes of ``spec`` not yet stored; yields each one's metadata.

    Args:
        spec: What to collect.
        workers: Worker processes (1 runs in this process).
        resume: Skip the episodes whose shard exists; without it, existing data is an error.

    Raises:
        FileExistsError: Data for ``spec.dataset_id`` exists and ``resume`` is false.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    layout = spec.layout
    if not resume and (layout.finished() or layout.final.exists()):
        raise FileExistsError(f"{spec.dataset_id} already has data under {spec.root}; "
                              "pass resume=True (--resume) or choose another id")
    if spec.instances is not None:
        instance_options(spec.instances, spec.n_episodes - 1)  # fail fast on a short file
    gym.make(spec.env_id, **dict(spec.env_kwargs)).close()  # fail fast on a bad id or kwarg
    layout.clean()
    done = set(layout.finished())
    todo = [k for k in range(spec.n_episodes) if k not in done]
    if workers == 1:
        for k in todo:
            yield collect_episode(spec, k)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(collect_episode, spec, k) for k in todo]
        for future in as_completed(futures):
            yield future.result()


def merge(spec: CollectSpec) -> Any:
    """Merge the finished shards of ``spec`` into its Minari dataset (returns it)."""
    return merge_shards(spec.layout, spec.metadata())
