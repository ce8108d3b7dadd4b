"""Policy specs: one string names any policy the evaluation harness can run.

``expert`` (the ReloPush planner-as-policy), ``random`` (uniform actions), ``ppo:PATH``,
``sac:PATH``, ``tqc:PATH`` (SB3 / sb3-contrib zips, with their ``.json`` metadata and
``.vecnormalize.pkl`` statistics beside them, see :mod:`agents.rl.artifacts`),
``bcppo:PATH`` for PPO fine-tuned from a behaviour-cloning policy, and ``chunk:PATH`` (a
chunked imitation policy, :mod:`agents.imitation.chunk`; it keeps its recurrent state
between calls, since the harness drops it). The kind states the training origin (metadata
``origin``): ``ppo:`` refuses a BC-fine-tuned model and ``bcppo:`` one trained from
scratch, so a fine-tuned model never passes as from-scratch RL. Other kinds register a
loader with :func:`register_policy` (e.g. ``bc:`` / ``dagger:`` from ``agents.imitation``)::

    register_policy("bc", lambda arg: MyLoader(arg))

A loader gives the env kwargs the policy needs (a model trained on the ``ego`` observation
needs that mode) and builds the policy on the env. Every policy has SB3's ``predict``.
Normalisation files are pickles: load only files you trust.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

__all__ = ["BuildContext", "Policy", "PolicyLoader", "PolicySpecError", "RandomPolicy",
           "SB3Policy", "parse_policy", "policy_kinds", "register_policy"]


class PolicySpecError(ValueError):
    """A policy spec that names no known kind or a missing file; the message says which."""


class Policy(Protocol):
    """What the harness needs: SB3's ``predict``."""

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The action for ``observation`` (and a recurrent state, unused here)."""


@dataclass(frozen=True)
class BuildContext:
    """What a loader may use to build a policy for one episode.

    Attributes:
        seed: The episode's seed (random policies draw from it).
        planner: Planner name (expert).
        planner_config: ``PlannerConfig`` or None (expert).
        expert: ``ExpertConfig`` (expert).
    """

    seed: int = 0
    planner: str = "relopush"
    planner_config: Any = None
    expert: Any = None


class PolicyLoader(Protocol):
    """A parsed spec: the env kwargs the policy needs, and how to build it on an env."""

    @property
    def spec(self) -> str:
        """The spec string it was parsed from."""

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """``gym.make`` kwargs the policy was made for (obs mode ...)."""

    def build(self, env: Any, ctx: BuildContext) -> Policy:
        """The policy, acting in ``env``."""


class RandomPolicy:
    """Uniform random actions from a seeded generator (a floor for every table)."""

    def __init__(self, action_space: Any, seed: int) -> None:
        self.space = action_space
        self.rng = np.random.default_rng(seed)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """A uniform action in the action box."""
        lo, hi = self.space.low, self.space.high
        return self.rng.uniform(lo, hi).astype(self.space.dtype), None


class SB3Policy:
    """An SB3 model, its saved observation normalisation (frozen) and its stop deadband.

    ``stop_below`` > 0: speed commands ``|a0| < stop_below`` are sent as exactly 0, as the
    model was trained (``agents.rl.actions``; its ``.json`` records the value).
    """

    def __init__(self, model: Any, normalization: Any = None, stop_below: float = 0.0) -> None:
        self.model, self.normalization, self.stop_below = model, normalization, stop_below

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The model's action for the normalised observation (deterministic by default)."""
        if self.normalization is not None:
            observation = self.normalization.normalize_obs(observation)
        action, state = self.model.predict(observation, state, episode_start, deterministic)
        if self.stop_below > 0.0:
            from agents.rl.actions import stop_action

            action = stop_action(action, self.stop_below)
        return action, state


@dataclass(frozen=True)
class _ExpertLoader:
    spec: str = "expert"

    @property
    def env_kwargs(self) -> dict[str, Any]:
        return {}

    def build(self, env: Any, ctx: BuildContext) -> Policy:
        from agents.expert import ExpertConfig, ReloPushExpert, execution_planner
        from agents.expert.config import expert_for_env
        from planners import make_planner
        from relopush_gym.envs.state_source import EnvStateSource

        cfg = expert_for_env(ctx.expert if ctx.expert is not None else ExpertConfig(), env)
        if hasattr(env.unwrapped, "target"):  # Reach: no box, a car pose to park at
            return ReloPushExpert(env, _reach_planner(env, ctx), cfg)
        tol = EnvStateSource(env).goal_tolerance  # the env's success test, for the planner
        planner = (execution_planner(ctx.planner, cfg, tol) if ctx.planner_config is None
                   else make_planner(ctx.planner, ctx.planner_config.with_(
                       goal_tolerance=tol.position, yaw_tolerance=tol.yaw)))
        return ReloPushExpert(env, planner, cfg)


def _reach_planner(env: Any, ctx: BuildContext) -> Any:
    """Hybrid A* to the Reach env's target pose (read at every plan call)."""
    from agents.expert.planning import TargetPlanner
    from planners.reach_planner import ReachPlanner

    unwrapped = env.unwrapped
    return TargetPlanner(ReachPlanner(ctx.planner_config), lambda: unwrapped.target)


@dataclass(frozen=True)
class _RandomLoader:
    spec: str = "random"

    @property
    def env_kwargs(self) -> dict[str, Any]:
        return {}

    def build(self, env: Any, ctx: BuildContext) -> Policy:
        return RandomPolicy(env.action_space, ctx.seed)


#: Loading an off-policy model for acting: a one-transition plain buffer instead of the
#: trained one (a 300k buffer is allocated on load, and HER's needs an env).
_NO_BUFFER: dict[str, Any] = {"buffer_size": 1, "replay_buffer_class": None,
                              "replay_buffer_kwargs": {}}


@dataclass(frozen=True)
class _SB3Loader:
    spec: str
    algo: str
    path: Path
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def env_kwargs(self) -> dict[str, Any]:
        return dict(self.meta.get("env_kwargs", {}))

    def build(self, env: Any, ctx: BuildContext) -> Policy:
        import torch

        from agents.rl.algos import algo_class
        from agents.rl.artifacts import PolicyFiles

        # One thread: a single observation's forward pass is ~10x slower with several
        # threads on a loaded 2-core machine (docs/rl.md).
        torch.set_num_threads(1)
        files = PolicyFiles(self.path)
        model = algo_class(self.algo).load(str(self.path), device="cpu",
                                           custom_objects=_NO_BUFFER if self.algo != "ppo"
                                           else None)
        norm = None
        if files.normalization.is_file():
            with open(files.normalization, "rb") as f:
                norm = pickle.load(f)  # noqa: S301 (the run's own statistics)
            norm.training = False
        return SB3Policy(model, norm, float(self.meta.get("stop_below", 0.0)))


def _model_path(kind: str, arg: str | None) -> Path:
    """The zip of ``kind:arg``; a missing file names its ``bc``-prefixed twin if one exists."""
    if not arg:
        raise PolicySpecError(f"policy '{kind}:' needs a model path, e.g. "
                              f"{kind}:agents/zoo/{kind}_ReloPush-Reach-v0.zip")
    path = Path(arg)
    if path.suffix != ".zip":
        path = path.with_name(path.name + ".zip")
    if not path.is_file():
        twin = path.with_name("bc" + path.name)
        hint = (f" ({twin} is the BC-fine-tuned model: bc{kind}:{twin})" if twin.is_file()
                else "")
        raise PolicySpecError(f"policy {kind}:{arg}: model file not found: {path}{hint}")
    return path


#: The kind that names each training origin (the other kinds refuse such a model).
_KIND_OF_ORIGIN = {"demonstrations": "bc", "bc-finetune": "bcppo"}


def _sb3(algo: str, kind: str | None = None,
         origins: tuple[str, ...] = ("scratch", "finetune")) -> Callable[[str | None],
                                                                   PolicyLoader]:
    """Loader of ``kind:PATH`` (default ``algo``) for models of the given training origins."""
    name = kind or algo

    def load(arg: str | None) -> PolicyLoader:
        from agents.rl.artifacts import PolicyFiles, training_origin

        path = _model_path(name, arg)
        meta = PolicyFiles(path).read_meta()
        origin = training_origin(meta)
        if origin not in origins:
            right = _KIND_OF_ORIGIN.get(origin, algo)
            raise PolicySpecError(f"policy {name}:{arg}: the model's training origin is "
                                  f"{origin!r}; name it {right}:{arg}")
        return _SB3Loader(f"{name}:{arg}", algo, path, meta)
    return load


def _plain(kind: str, loader: PolicyLoader) -> Callable[[str | None], PolicyLoader]:
    def load(arg: str | None) -> PolicyLoader:
        if arg:
            raise PolicySpecError(f"policy {kind!r} takes no argument, got {kind}:{arg}")
        return loader
    return load


def _imitation(kind: str) -> Callable[[str | None], PolicyLoader]:
    """``bc:PATH`` / ``dagger:PATH``: a policy from ``relopush imitate``, saved as a PPO zip."""
    ppo = _sb3("ppo", kind, ("demonstrations",))

    def load(arg: str | None) -> PolicyLoader:
        loader = ppo(arg)
        assert isinstance(loader, _SB3Loader)
        return replace(loader, spec=f"{kind}:{arg}")
    return load


@dataclass(frozen=True)
class _ChunkLoader:
    spec: str
    path: Path

    @property
    def env_kwargs(self) -> dict[str, Any]:
        return {}  # the flat ``state`` observation, the env's default

    def build(self, env: Any, ctx: BuildContext) -> Policy:
        import torch

        from agents.imitation.chunk import StatefulChunk, load_chunk

        torch.set_num_threads(1)
        return StatefulChunk(load_chunk(self.path))


def _chunk(arg: str | None) -> PolicyLoader:
    """``chunk:PATH``: a chunked (history + action chunk) policy of agents.imitation.chunk."""
    if not arg:
        raise PolicySpecError("policy 'chunk:' needs a model path, e.g. "
                              "chunk:agents/zoo/chunk_ReloPush-Push1-v0.zip")
    path = Path(arg)
    if path.suffix != ".zip":
        path = path.with_name(path.name + ".zip")
    if not path.is_file():
        raise PolicySpecError(f"policy chunk:{arg}: model file not found: {path}")
    return _ChunkLoader(f"chunk:{arg}", path)


_KINDS: dict[str, Callable[[str | None], PolicyLoader]] = {
    "expert": _plain("expert", _ExpertLoader()),
    "random": _plain("random", _RandomLoader()),
    "ppo": _sb3("ppo"), "sac": _sb3("sac"), "tqc": _sb3("tqc"),
    "bcppo": _sb3("ppo", "bcppo", ("bc-finetune",)),
    "bc": _imitation("bc"), "dagger": _imitation("dagger"), "chunk": _chunk,
}


def register_policy(kind: str, loader: Callable[[str | None], PolicyLoader]) -> None:
    """Make ``kind`` or ``kind:ARG`` specs build through ``loader(ARG or None)``.

    Raises:
        ValueError: ``kind`` is already registered or is not a plain word.
    """
    if not kind.isidentifier() or kind in _KINDS:
        raise ValueError(f"cannot register policy kind {kind!r} (taken or not a word)")
    _KINDS[kind] = loader


def policy_kinds() -> tuple[str, ...]:
    """The registered kinds."""
    return tuple(_KINDS)


def parse_policy(spec: str) -> PolicyLoader:
    """The loader of ``spec`` (``expert``, ``random``, ``ppo:PATH`` ...).

    Raises:
        PolicySpecError: Unknown kind, missing argument or missing file.
    """
    kind, _, arg = spec.partition(":")
    if kind not in _KINDS:
        raise PolicySpecError(f"unknown policy {spec!r}: kinds are {', '.join(_KINDS)} "
                              f"(e.g. expert, random, ppo:PATH.zip)")
    return _KINDS[kind](arg or None)
