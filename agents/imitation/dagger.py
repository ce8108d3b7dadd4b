"""DAgger: learner rollouts with expert labels, aggregation, retraining.

Round ``r`` runs ``episodes_per_round`` episode seeds in one of two ways (``mixing``):

* ``"step"``: every step executes the expert's action with probability
  ``beta_r = beta0 * beta_decay ** r`` and the learner's otherwise (Ross et al. 2011, the
  per-step mixture); every visited state is labelled with the expert's action
  (:class:`~agents.imitation.labeller.ExpertLabeller`).
* ``"takeover"``: the learner drives to a random switch step and the expert drives from
  there; the expert's part is stored (:mod:`agents.imitation.takeover`).

The pairs are added to the training set, on which the policy is trained further (warm
start) or afresh (``retrain``). Each round's episodes are stored as a Minari dataset whose
actions are the labels (``source`` = ``dagger``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.policies import ActorCriticPolicy

from agents.datasets.recorder import RecordEpisode
from agents.imitation.bc import BCConfig, BCHistory, make_policy, train_bc
from agents.imitation.data import Demonstrations
from agents.imitation.labeller import ExpertLabeller, LabelCost
from agents.imitation.takeover import TakeoverConfig, takeover_rollouts

logger = logging.getLogger(__name__)

__all__ = ["MIXING", "DAggerConfig", "RoundResult", "dagger_round", "labelled_rollout"]

#: How a round's rollouts mix learner and expert (:class:`DAggerConfig`).
MIXING = ("step", "takeover")


@dataclass(frozen=True, slots=True)
class DAggerConfig:
    """Settings of DAgger.

    Attributes:
        rounds: Rollout-label-train rounds.
        episodes_per_round: Learner episodes per round.
        beta0: Probability of executing the expert's action in round 0.
        beta_decay: Factor on beta per round.
        max_steps: Step cap of a rollout episode (a lost learner wanders otherwise).
        seed: Episode seeds of round r are ``seed + r * episodes_per_round + k`` (away from
            the evaluation seeds 100000.. of docs/rl.md and docs/imitation.md, so a policy is
            never evaluated on a layout it was trained on).
        bc: Training settings per round (``epochs`` are the epochs per round).
        off_path: The labeller re-plans when the car is farther than this from its plan [m]
            (:class:`~agents.imitation.labeller.ExpertLabeller`).
        off_heading: ... or its heading is farther than this from the nearest plan pose [rad].
        mixing: ``"step"`` (per-step beta mixing, labels from the labeller) or
            ``"takeover"`` (the expert takes over at a random step; beta, ``off_path`` and
            ``off_heading`` are then unused).
        takeover: Settings of the take-over rollouts.
        retrain: Train a fresh policy on the aggregate every round (Ross et al. 2011)
            instead of training the current one further for ``bc.epochs``.
    """

    rounds: int = 4
    episodes_per_round: int = 20
    beta0: float = 0.5
    beta_decay: float = 0.5
    max_steps: int = 1500
    seed: int = 200_000
    bc: BCConfig = field(default_factory=lambda: BCConfig(epochs=8))
    off_path: float = 0.2
    off_heading: float = 0.6
    mixing: str = "step"
    takeover: TakeoverConfig = field(default_factory=TakeoverConfig)
    retrain: bool = False

    def __post_init__(self) -> None:
        if self.mixing not in MIXING:
            raise ValueError(f"DAggerConfig.mixing must be one of {MIXING}, got "
                             f"{self.mixing!r}")
        if self.rounds < 1 or self.episodes_per_round < 1 or self.max_steps < 1:
            raise ValueError("DAggerConfig.rounds, episodes_per_round and max_steps must be "
                             f">= 1, got {self.rounds}, {self.episodes_per_round}, "
                             f"{self.max_steps}")
        if not (self.off_path > 0.0 and self.off_heading > 0.0):
            raise ValueError(f"DAggerConfig.off_path and off_heading must be > 0, got "
                             f"{self.off_path}, {self.off_heading}")
        if not 0.0 <= self.beta0 <= 1.0 or not 0.0 <= self.beta_decay <= 1.0:
            raise ValueError(f"DAggerConfig.beta0 and beta_decay must be in [0, 1], got "
                             f"{self.beta0}, {self.beta_decay}")

    def beta(self, r: int) -> float:
        """The mixing probability of round ``r``."""
        return self.beta0 * self.beta_decay ** r


@dataclass(frozen=True, slots=True)
class Rollout:
    """One labelled learner episode.

    Attributes:
        recorder: The recorded episode; its actions are the expert's labels.
        seed: Reset seed.
        success: The env reported success.
        expert_steps: Steps that executed the expert's action.
        valid: Per step, whether the label came from a plan (not a stop after a failure).
        switch: Take-over rollouts: steps the learner drove before the recorded part.
    """

    recorder: RecordEpisode
    seed: int
    success: bool
    expert_steps: int
    valid: np.ndarray
    switch: int = 0


def labelled_rollout(env: RecordEpisode, labeller: ExpertLabeller, policy: ActorCriticPolicy,
                     beta: float, seed: int, max_steps: int, rng: np.random.Generator,
                     options: dict[str, Any] | None = None) -> Rollout:
    """Run one beta-mixed episode; every step stores the expert's label as its action."""
    obs, info = env.reset(seed=seed, options=options)
    n_expert, valid, first = 0, [], True
    for _ in range(max_steps):
        label = labeller.label(episode_start=first)
        first = False
        valid.append(labeller.valid)
        if rng.random() < beta:
            action, n_expert = label, n_expert + 1
        else:
            action = np.asarray(policy.predict(obs, deterministic=True)[0], dtype=np.float32)
        obs, _, terminated, truncated, info = env.step(action)
        env.actions[-1] = np.asarray(label, dtype=np.float32)
        if terminated or truncated:
            break
    return Rollout(env, seed, bool(info.get("is_success", False)), n_expert,
                   np.asarray(valid, dtype=bool))


@dataclass(frozen=True, slots=True)
class RoundResult:
    """What one DAgger round did.

    Attributes:
        round: Round index.
        beta: Mixing probability used.
        rollouts: The round's labelled episodes.
        cost: Label cost counters of the round.
        history: Training losses of the round.
        n_pairs: Training pairs after aggregation.
        rollout_success: Share of the round's seeds solved: by the mixed rollouts, or (take-
            over) by the learner alone.
    """

    round: int
    beta: float
    rollouts: list[Rollout]
    cost: LabelCost
    history: BCHistory
    n_pairs: int
    rollout_success: float


def _pairs(rollouts: list[Rollout], first_episode: int) -> Demonstrations:
    obs, act, eps = [], [], []
    for k, ro in enumerate(rollouts):
        keep = ro.valid
        o = np.asarray(ro.recorder.observations[:-1], dtype=np.float32)[keep]
        obs.append(o)
        act.append(np.asarray(ro.recorder.actions, dtype=np.float32)[keep])
        eps.append(np.full(len(o), first_episode + k, dtype=np.int64))
    return Demonstrations(np.concatenate(obs), np.concatenate(act), np.concatenate(eps))


def dagger_round(r: int, policy: ActorCriticPolicy, demos: Demonstrations,
                 make_env: Callable[[], gym.Env], config: DAggerConfig,
                 options: Callable[[int], dict[str, Any] | None] = lambda k: None,
                 on_rollout: Callable[[Rollout], None] | None = None
                 ) -> tuple[Demonstrations, RoundResult]:
    """One round: roll out, label, aggregate into ``demos``, train ``policy`` (in place).

    Args:
        r: Round index (sets beta and the seeds).
        policy: The learner (trained in place).
        demos: The aggregated training set so far.
        make_env: Builds the env for the rollouts.
        config: DAgger settings.
        options: Reset options per episode seed (e.g. an instance line).
        on_rollout: Called with every finished rollout (storing it, progress bars).

    Returns:
        The aggregated set and the round's result.
    """
    seeds = [config.seed + r * config.episodes_per_round + k
             for k in range(config.episodes_per_round)]
    rng = np.random.default_rng(config.seed + r)
    run = _takeover_round if config.mixing == "takeover" else _mixed_round
    rollouts, success, cost = run(policy, make_env, seeds, config, config.beta(r), rng,
                                  options, on_rollout)
    if rollouts:
        demos = demos + _pairs(rollouts, 0)
    if config.retrain:
        _reinitialise(policy, config.bc)
    history = train_bc(policy, demos, config.bc)
    logger.info("dagger round %d (%s): %d pairs, success %.2f, %.1f labels/plan", r,
                config.mixing, len(demos), success, cost.labels_per_plan)
    return demos, RoundResult(r, config.beta(r), rollouts, cost, history, len(demos), success)


_Round = tuple[list[Rollout], float, LabelCost]


def _mixed_round(policy: ActorCriticPolicy, make_env: Callable[[], gym.Env], seeds: list[int],
                 config: DAggerConfig, beta: float, rng: np.random.Generator,
                 options: Callable[[int], dict[str, Any] | None],
                 on_rollout: Callable[[Rollout], None] | None) -> _Round:
    """Per-step beta-mixed rollouts, every state labelled by the labeller."""
    env = RecordEpisode(make_env())
    labeller = ExpertLabeller(env, off_path=config.off_path, off_heading=config.off_heading)
    rollouts = []
    try:
        for seed in seeds:
            ro = labelled_rollout(env, labeller, policy, beta, seed, config.max_steps, rng,
                                  options(seed))
            rollouts.append(ro)
            if on_rollout is not None:
                on_rollout(ro)
            # The recorder is reused: hand the finished episode its own lists.
            env = _fresh(env)
    finally:
        env.close()
    return rollouts, float(np.mean([ro.success for ro in rollouts])), labeller.cost


def _takeover_round(policy: ActorCriticPolicy, make_env: Callable[[], gym.Env],
                    seeds: list[int], config: DAggerConfig, beta: float,
                    rng: np.random.Generator, options: Callable[[int], dict[str, Any] | None],
                    on_rollout: Callable[[Rollout], None] | None) -> _Round:
    """The learner drives, the expert takes over; only the expert's parts are stored."""
    solved, takeovers, cost = takeover_rollouts(make_env(), policy, seeds, config.takeover,
                                                rng, options)
    rollouts = [Rollout(t.recorder, t.seed, True, t.recorder.n_steps,
                        np.ones(t.recorder.n_steps, dtype=bool), t.switch) for t in takeovers]
    for ro in rollouts:
        if on_rollout is not None:
            on_rollout(ro)
    return rollouts, float(np.mean(solved)), cost


def _reinitialise(policy: ActorCriticPolicy, bc: BCConfig) -> None:
    """Reset ``policy``'s weights to a fresh network's (seeded by ``bc.seed``)."""
    fresh = make_policy(policy.observation_space, policy.action_space, bc)
    policy.load_state_dict(fresh.state_dict())


def _fresh(env: RecordEpisode) -> RecordEpisode:
    """A new recorder on the same inner env (the old one keeps its episode's lists)."""
    return RecordEpisode(env.env, env.record_infos)
