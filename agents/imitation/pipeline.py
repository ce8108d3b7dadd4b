"""End-to-end imitation runs: datasets in, a saved SB3 policy (and DAgger datasets) out.

:func:`run_bc` trains on Minari datasets (one policy, or an ensemble of several BC seeds);
:func:`run_dagger` starts from BC and runs DAgger rounds, storing every round's labelled
episodes as shards of a Minari dataset ``<namespace>/dagger-v0`` in the same datasets root.
Both save ``<out>/<algo>_<env id>.zip`` (a PPO zip) and a JSON of what they did beside it.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import minari
import numpy as np
from stable_baselines3.common.policies import ActorCriticPolicy

import relopush_gym  # noqa: F401  (registers the env ids)
from agents.datasets.metadata import dataset_metadata, flat_metadata, package_versions
from agents.datasets.shards import DatasetLayout, ShardWriter, datasets_root, merge_shards
from agents.imitation.bc import BCConfig, OnEpoch, make_policy, policy_kwargs, train_bc
from agents.imitation.dagger import DAggerConfig, Rollout, RoundResult, dagger_round
from agents.imitation.data import Demonstrations, load_datasets
from agents.imitation.ensemble import combine
from agents.imitation.policy import load_policy, save_policy

logger = logging.getLogger(__name__)

__all__ = ["ImitateSpec", "dagger_dataset_id", "run_bc", "run_dagger"]


@dataclass(frozen=True, slots=True)
class ImitateSpec:
    """What to learn from and where to put it.

    Attributes:
        root: Minari datasets root.
        dataset_ids: Datasets to learn from (one env spec).
        out: Output directory of the policy zip.
        bc: BC settings (for DAgger: the initial BC).
        dagger: DAgger settings.
        successful_only: Learn only from episodes whose metadata says success.
        max_episodes: Use only the first n episodes (learning curves); None: all.
        init: DAgger: start from this policy zip instead of training BC first.
        ensemble: BC: train this many members (seeds ``bc.seed + k``) on the same data
            and save their :class:`~agents.imitation.ensemble.EnsemblePolicy` (each
            member is kept under ``<out>/members/``, and a finished member is reused).
    """

    root: str
    dataset_ids: tuple[str, ...]
    out: str
    bc: BCConfig = field(default_factory=BCConfig)
    dagger: DAggerConfig = field(default_factory=DAggerConfig)
    successful_only: bool = True
    max_episodes: int | None = None
    init: str | None = None
    ensemble: int = 1

    def __post_init__(self) -> None:
        if self.ensemble < 1:
            raise ValueError(f"ImitateSpec.ensemble must be >= 1, got {self.ensemble}")


def env_of(spec: ImitateSpec) -> tuple[str, dict[str, Any]]:
    """The env id and ``gym.make`` kwargs of the first dataset (its stored spec)."""
    with datasets_root(Path(spec.root)):
        env_spec = minari.load_dataset(spec.dataset_ids[0]).env_spec
    if env_spec is None:
        raise ValueError(f"{spec.dataset_ids[0]} stores no env spec")
    return env_spec.id, dict(env_spec.kwargs)


def policy_path(spec: ImitateSpec, algo: str, env_id: str) -> Path:
    """``<out>/<algo>_<env id>.zip``."""
    return Path(spec.out) / f"{algo}_{env_id}.zip"


def _demos(spec: ImitateSpec) -> Demonstrations:
    demos = load_datasets(spec.root, spec.dataset_ids, spec.successful_only)
    return demos if spec.max_episodes is None else demos.first_episodes(spec.max_episodes)


def _bc(spec: ImitateSpec, env_id: str, kwargs: dict[str, Any], demos: Demonstrations,
        on_epoch: OnEpoch | None = None) -> tuple[ActorCriticPolicy, dict[str, Any]]:
    env = gym.make(env_id, **kwargs)
    policy = make_policy(env.observation_space, env.action_space, spec.bc)
    env.close()
    history = train_bc(policy, demos, spec.bc, on_epoch)
    return policy, {"bc_train_loss": history.train_loss, "bc_val_loss": history.val_loss}


def _info(spec: ImitateSpec, algo: str, env_id: str, kwargs: dict[str, Any],
          demos: Demonstrations) -> dict[str, Any]:
    return {"algo": algo, "env_id": env_id, "env_kwargs": kwargs,
            "datasets": list(spec.dataset_ids), "root": spec.root,
            "n_pairs": len(demos), "n_episodes": demos.n_episodes,
            "bc": asdict(spec.bc), "versions": package_versions()}


def run_bc(spec: ImitateSpec, on_epoch: OnEpoch | None = None) -> tuple[Path, dict[str, Any]]:
    """Behaviour cloning (of one policy or an ensemble); returns the saved zip and record."""
    env_id, kwargs = env_of(spec)
    demos = _demos(spec)
    path = policy_path(spec, "bc", env_id)
    if spec.ensemble == 1:
        policy, losses = _bc(spec, env_id, kwargs, demos, on_epoch)
        info = _info(spec, "bc", env_id, kwargs, demos) | losses
        return save_policy(policy, path, policy_kwargs(spec.bc), info), info
    members, records = [], []
    for k in range(spec.ensemble):
        member, record = _member(spec, k, env_id, kwargs, demos, on_epoch)
        members.append(member)
        records.append(record)
    info = _info(spec, "bc", env_id, kwargs, demos) | {
        "ensemble": records, "bc_val_loss": [float(np.mean([r["bc_val_loss"][-1]
                                                            for r in records]))]}
    kw = policy_kwargs(spec.bc) | {"n_members": spec.ensemble}
    return save_policy(combine(members, policy_kwargs(spec.bc)), path, kw, info), info


def _member(spec: ImitateSpec, k: int, env_id: str, kwargs: dict[str, Any],
            demos: Demonstrations, on_epoch: OnEpoch | None = None
            ) -> tuple[ActorCriticPolicy, dict[str, Any]]:
    """Ensemble member ``k`` (BC seed ``bc.seed + k``): loaded if saved, else trained."""
    member_spec = replace(spec, bc=replace(spec.bc, seed=spec.bc.seed + k), ensemble=1,
                          out=str(Path(spec.out) / "members" / str(k)))
    path = policy_path(member_spec, "bc", env_id)
    info = _info(member_spec, "bc", env_id, kwargs, demos)
    if path.is_file():
        saved = json.loads(path.with_suffix(".json").read_text("utf-8"))
        if any(saved.get(key) != json.loads(json.dumps(info[key], default=str))
               for key in ("datasets", "n_pairs", "bc")):
            raise ValueError(f"{path} was trained on other data or settings; remove it or "
                             "choose another --out")
        logger.info("ensemble member %d: reusing %s", k, path)
        return load_policy(path), saved
    policy, losses = _bc(member_spec, env_id, kwargs, demos, on_epoch)
    info |= losses
    save_policy(policy, path, policy_kwargs(member_spec.bc), info)
    return policy, info


def dagger_dataset_id(expert_id: str) -> str:
    """``relopush/m3/expert-v0`` -> ``relopush/m3/dagger-v0`` (the same namespace)."""
    head, _, _ = expert_id.rpartition("/")
    return f"{head}/dagger-v0" if head else "dagger-v0"


class _RoundStore:
    """Writes DAgger rollouts as shards of the dagger dataset (episode = round * n + k)."""

    def __init__(self, spec: ImitateSpec, env_id: str, kwargs: dict[str, Any]) -> None:
        self.layout = DatasetLayout(Path(spec.root), dagger_dataset_id(spec.dataset_ids[0]))
        self.layout.clean()
        env = gym.make(env_id, **kwargs)
        what = ("episodes from the step where the expert took over from the learner "
                "(switch_step), actions the expert's" if spec.dagger.mixing == "takeover"
                else "states the learner visited, actions the expert's labels")
        self.meta = dataset_metadata("dagger", f"DAgger rounds on {env_id}: {what}")
        assert env.spec is not None
        self.writer = ShardWriter(self.layout, env.spec, env.observation_space,
                                  env.action_space, self.meta)
        env.close()
        self.round, self.k, self.beta, self.mixing = 0, 0, 1.0, spec.dagger.mixing
        self.offset = 1 + max(self.layout.finished(), default=-1)

    def __call__(self, ro: Rollout) -> None:
        md = {"source": "dagger", "policy": "dagger", "seed": ro.seed, "round": self.round,
              "mixing": self.mixing, "switch_step": ro.switch,
              "beta": self.beta, "success": ro.success, "failed": not ro.success,
              "expert_steps": ro.expert_steps, "valid_label_fraction": float(ro.valid.mean()),
              "episode_index": self.offset + self.k, "versions": package_versions()}
        self.writer.write(self.offset + self.k, ro.recorder.buffer(ro.seed, cut=True),
                          flat_metadata(md))
        self.k += 1


def run_dagger(spec: ImitateSpec, on_round: Callable[[RoundResult, Path], None] | None = None
               ) -> tuple[Path, dict[str, Any]]:
    """BC on the datasets, then DAgger rounds; saves after every round (a checkpoint).

    Args:
        spec: Data, output and settings.
        on_round: Called after each round with its result and the saved zip (evaluation,
            learning curves).
    """
    env_id, kwargs = env_of(spec)
    demos = _demos(spec)
    if spec.init is None:
        policy, losses = _bc(spec, env_id, kwargs, demos)
    else:
        policy, losses = load_policy(spec.init), {"init": spec.init, "bc_val_loss": [math.nan]}
    rounds: list[dict[str, Any]] = []
    info: dict[str, Any] = _info(spec, "dagger", env_id, kwargs, demos) | losses | {
        "dagger": asdict(spec.dagger), "rounds": rounds}
    roll_kwargs: dict[str, Any] = kwargs | {"max_episode_steps": spec.dagger.max_steps}
    store = _RoundStore(spec, env_id, kwargs)
    path = policy_path(spec, "dagger", env_id)
    for r in range(spec.dagger.rounds):
        store.round, store.beta = r, spec.dagger.beta(r)
        demos, result = dagger_round(r, policy, demos, lambda: gym.make(env_id, **roll_kwargs),
                                     spec.dagger, on_rollout=store)
        rounds.append(_round_record(result))
        info["n_pairs"] = len(demos)
        save_policy(policy, path, policy_kwargs(spec.bc), info)
        if on_round is not None:
            on_round(result, path)
    merge_shards(store.layout, store.meta)
    return path, info


def _round_record(result: RoundResult) -> dict[str, Any]:
    c = result.cost
    return {"round": result.round, "beta": result.beta, "n_pairs": result.n_pairs,
            "rollout_success": result.rollout_success, "stored_rollouts": len(result.rollouts),
            "labels": c.labels, "plans": c.plans, "plan_time_s": c.plan_time_s,
            "plans_per_second": c.plans_per_second, "labels_per_plan": c.labels_per_plan,
            "reanchors": c.reanchors, "failed_plans": c.failed_plans,
            "train_loss": result.history.train_loss[-1], "val_loss": result.history.val_loss[-1]}


def save_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as JSON atomically."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=1, default=str), encoding="utf-8")
    tmp.replace(path)
