"""Reading runs back for ``relopush compare``: evaluation rows per scenario and learning curves.

A source is a training run directory (``run.json``, ``learning.jsonl``, ``eval.jsonl``;
see :mod:`agents.rl.artifacts`) or a JSONL file of evaluation records (e.g. the expert's,
from ``relopush eval``). Records are grouped by env id and method; each source counts as
one seed of its method, and headline figures are mean +- std over seeds. Every source has a
training origin (``reference`` for the expert and random policies, else
:data:`agents.rl.artifacts.ORIGINS`), so that the page keeps RL from scratch, imitation and
fine-tuned RL apart.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Curve", "MethodRow", "Source", "load_source", "method_rows"]


@dataclass(frozen=True)
class Curve:
    """A learning curve: evaluation success rate against env steps and wall-clock [s]."""

    timesteps: tuple[int, ...]
    wall_s: tuple[float, ...]
    success: tuple[float, ...]


@dataclass(frozen=True)
class Source:
    """One run (or records file).

    Attributes:
        label: Method name (``ppo``, ``sac+her``, ``expert`` ...).
        env_id: The scenario (from the run or the records).
        records: Evaluation records (:meth:`agents.evaluation.EpisodeMetrics.to_json`).
        curve: The learning curve, or None (no training).
        timesteps: Training env steps (0 without training).
        wall_s: Training wall-clock [s].
        path: Where it was read from.
        origin: ``reference``, ``scratch``, ``demonstrations``, ``bc-finetune`` or
            ``finetune``.
    """

    label: str
    env_id: str
    records: tuple[dict[str, Any], ...]
    curve: Curve | None
    timesteps: int
    wall_s: float
    path: str
    origin: str = "scratch"


def _jsonl(path: Path) -> list[dict[str, Any]]:
    if not path.is_file():
        return []
    with open(path, encoding="utf-8") as f:
        return [json.loads(line) for line in f if line.strip()]


def _policy_of_spec(spec: str) -> tuple[str, str]:
    """Method and training origin of a records file's policy spec (``ppo:PATH`` -> ``ppo``).

    ``bc+ppo`` when the model's metadata (the JSON beside a shipped zip) names the BC or
    DAgger policy it started from (``init``) or the spec is ``bcppo:``: a fine-tuned model
    must not be counted as a seed of the from-scratch method.
    """
    from agents.rl.artifacts import PolicyFiles, training_origin

    kind, _, path = spec.partition(":")
    if not path:
        return kind, "reference" if kind in ("expert", "random") else "scratch"
    meta = PolicyFiles(Path(path)).read_meta()
    origin = "bc-finetune" if kind == "bcppo" else training_origin(meta)
    algo = "ppo" if kind == "bcppo" else kind
    init = meta.get("init")
    if isinstance(init, dict) and init.get("algo"):
        return f"{init['algo']}+{algo}", origin
    return ("bc+ppo" if kind == "bcppo" else algo), origin


def _run_origin(path: Path, run: dict[str, Any]) -> str:
    """A run's origin: its ``model.json`` ``origin``, else ``bc-finetune`` with ``--init``."""
    from agents.rl.artifacts import read_json

    meta = path / "model.json"
    if meta.is_file() and "origin" in read_json(meta):
        return str(read_json(meta)["origin"])
    return "bc-finetune" if run.get("init") else "scratch"


def _curve(rows: list[dict[str, Any]]) -> Curve | None:
    if not rows:
        return None
    return Curve(tuple(int(r["timesteps"]) for r in rows),
                 tuple(float(r["wall_s"]) for r in rows),
                 tuple(float(r["success_rate"]) for r in rows))


def _run_sources(path: Path) -> list[Source]:
    """One source per env id of the run (a curriculum has one per stage's env)."""
    meta = json.loads((path / "run.json").read_text(encoding="utf-8"))
    run = meta["config"]
    label = run.get("label") or run["algo"] + ("+her" if run.get("her") else "") + (
        "+curriculum" if "curriculum" in meta else "")
    rows = _jsonl(path / "learning.jsonl")
    records = _jsonl(path / "eval.jsonl")
    state_path = path / "checkpoints" / "latest.state.json"
    if not state_path.is_file():  # a kept record (docs/records/<run>/) has it at the top
        state_path = path / "state.json"
    origin = _run_origin(path, run)
    state = json.loads(state_path.read_text(encoding="utf-8")) if state_path.is_file() else {}
    envs = dict.fromkeys([str(run["env_id"])] + [str(r.get("env_id") or run["env_id"])
                                                 for r in rows + records])
    return [Source(label, env_id,
                   tuple(r for r in records if (r.get("env_id") or run["env_id"]) == env_id),
                   _curve([r for r in rows if (r.get("env_id") or run["env_id"]) == env_id]),
                   int(state.get("num_timesteps", 0)), float(state.get("wall_s", 0.0)),
                   str(path), origin)
            for env_id in envs]


def load_source(path: str | Path) -> list[Source]:
    """Read a run directory or a records JSONL file.

    A run gives one source per env id it trained or was evaluated on (a curriculum: one per
    stage's env); a records file gives one.

    Raises:
        ValueError: Neither a run directory nor a non-empty JSONL file, or records of
            several env ids or policies in one file.
    """
    p = Path(path)
    if p.is_dir():
        if not (p / "run.json").is_file():
            raise ValueError(f"{p}: a directory without run.json is not a run")
        return _run_sources(p)
    records = _jsonl(p)
    if not records:
        raise ValueError(f"{p}: no run directory and no evaluation records")
    envs = {r.get("env_id", "") for r in records}
    policies = {_policy_of_spec(spec)  # each distinct spec once: it may read a file
                for spec in {r.get("policy", "expert") for r in records}}
    if len(envs) != 1 or len(policies) != 1:
        raise ValueError(f"{p}: mixes env ids {sorted(envs)} or policies {sorted(policies)}")
    label, origin = policies.pop()
    return [Source(label, envs.pop(), tuple(records), None, 0, 0.0, str(p), origin)]


@dataclass(frozen=True)
class MethodRow:
    """One method on one scenario (means over seeds, each seed's mean over its episodes).

    Attributes:
        env_id: Scenario.
        label: Method.
        n_seeds: Sources with evaluation records.
        n_episodes: Episodes over all seeds.
        success: (mean, std) success rate over seeds.
        time_to_solve_s: (mean, std) simulated time of successful episodes [s].
        contact_losses: (mean, std) harness-measured contact releases per episode.
        episode_return: (mean, std) return per episode.
        final_box_error_m: (mean, std) largest final box position error per episode [m].
        train_steps: Mean training env steps per seed.
        train_wall_s: Mean training wall-clock per seed [s].
        origin: The sources' training origin (:attr:`Source.origin`).
    """

    env_id: str
    label: str
    n_seeds: int
    n_episodes: int
    success: tuple[float, float]
    time_to_solve_s: tuple[float, float]
    contact_losses: tuple[float, float]
    episode_return: tuple[float, float]
    final_box_error_m: tuple[float, float]
    train_steps: float
    train_wall_s: float
    origin: str = "scratch"


def _seed_means(sources: list[Source], value: Any, only_success: bool = False
                ) -> tuple[float, float]:
    means = []
    for s in sources:
        vals = [value(r) for r in s.records if r["success"] or not only_success]
        vals = [v for v in vals if v is not None and not math.isnan(v)]
        if vals:
            means.append(float(np.mean(vals)))
    if not means:
        return (math.nan, math.nan)
    return (float(np.mean(means)), float(np.std(means)))


def _max_error(r: dict[str, Any]) -> float:
    errs = r.get("final_position_errors_m") or []
    return float(max(errs)) if errs else math.nan


def method_rows(sources: list[Source]) -> list[MethodRow]:
    """One row per (env id, method) with evaluation records, sorted by env id then label."""
    groups: dict[tuple[str, str], list[Source]] = defaultdict(list)
    for s in sources:
        if s.records:
            groups[(s.env_id, s.label)].append(s)
    rows = []
    for (env_id, label), group in sorted(groups.items()):
        rows.append(MethodRow(
            env_id, label, len(group), sum(len(s.records) for s in group),
            _seed_means(group, lambda r: float(r["success"])),
            _seed_means(group, lambda r: float(r["execution_time_s"]), only_success=True),
            _seed_means(group, lambda r: float(r.get("n_contact_releases",
                                                     r["n_contact_losses"]))),
            _seed_means(group, lambda r: r.get("episode_return")),
            _seed_means(group, _max_error),
            float(np.mean([s.timesteps for s in group])),
            float(np.mean([s.wall_s for s in group])), group[0].origin))
    return rows
