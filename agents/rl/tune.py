"""Hyperparameter search with Optuna (the rl-baselines3-zoo convention), resumable.

Each trial samples PPO hyperparameters (:func:`sample_ppo`, the zoo's ranges narrowed to
what fits this machine's budgets), writes them as a one-entry zoo YAML in its own run
directory (so the trial is an ordinary ``relopush train`` run: ``run.json``,
``learning.jsonl``, ``model.zip``) and trains with :func:`agents.rl.train.train`. Every
training evaluation reports ``success rate + 1e-4 * mean return`` (the return breaks ties
while nothing succeeds) to the trial, at step = the evaluation's index; the median pruner
stops a trial below the median of earlier trials at the same evaluation (after
``n_startup_trials`` trials and ``n_warmup_evaluations`` evaluations). The objective is
the mean of the trial's last two evaluations.

The study lives in ``storage``: a SQLite file (``*.db``) or an Optuna journal file (any other
name). Running the same command again loads the study, marks trials left RUNNING by an
interrupted session as FAIL, and runs trials until ``n_trials`` have finished (complete or
pruned). Several processes may run the same command on one journal or SQLite file at once
(Optuna's own parallelism); ``summary.json`` in ``out`` is rewritten after every trial.
"""

from __future__ import annotations

import json
import logging
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3.common.callbacks import BaseCallback

from agents.rl.artifacts import write_json
from agents.rl.hyperparams import raw_entry
from agents.rl.train import TrainConfig, train

__all__ = ["TrialReporter", "TuneConfig", "open_storage", "sample_ppo", "study_summary", "tune"]

log = logging.getLogger(__name__)

#: The zoo's named network sizes (``net_arch`` for ``pi`` and ``vf``).
NET_ARCHS = {"tiny": [64], "small": [64, 64], "medium": [256, 256]}


@dataclass(frozen=True)
class TuneConfig:
    """One study (JSON-able; stored in ``summary.json``).

    Attributes:
        env_id: Registered env id (and the base entry's key).
        out: Folder of the trials' run directories and the summary.
        storage: Study storage: ``*.db`` (SQLite) or a journal file.
        study_name: Name inside the storage.
        n_trials: Finished trials (complete or pruned) the study should hold.
        timesteps: Env steps per trial.
        n_evaluations: Evaluations per trial (the pruner's checkpoints).
        eval_episodes: Episodes per evaluation.
        config: Base zoo YAML (None: the shipped ``ppo.yml``); sampled keys override it.
        env_kwargs: ``gym.make`` kwargs on top of the entry's.
        stop_below: The policy-side stop of every trial (``TrainConfig.stop_below``).
        seed: Seed of the sampler and of every trial's training.
        n_startup_trials: Trials before the pruner may prune.
        n_warmup_evaluations: Evaluations of a trial before it may be pruned.
    """

    env_id: str
    out: str
    storage: str
    study_name: str = "relopush"
    n_trials: int = 20
    timesteps: int = 100_000
    n_evaluations: int = 5
    eval_episodes: int = 20
    config: str | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    stop_below: float = 0.0
    seed: int = 0
    n_startup_trials: int = 5
    n_warmup_evaluations: int = 2

    def __post_init__(self) -> None:
        for name in ("n_trials", "timesteps", "n_evaluations", "eval_episodes"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")


def sample_ppo(trial: Any) -> dict[str, Any]:
    """PPO hyperparameters of one trial, as zoo YAML values.

    rl-zoo3's ``sample_ppo_params`` ranges, with networks and rollouts sized for a 2-core CPU.
    """
    n_steps = trial.suggest_categorical("n_steps", [64, 128, 256, 512])
    batch = trial.suggest_categorical("batch_size", [64, 128, 256, 512])
    net = trial.suggest_categorical("net_arch", list(NET_ARCHS))
    log_std = trial.suggest_float("log_std_init", -2.0, 0.0)
    layers = NET_ARCHS[net]
    return {
        "n_steps": n_steps, "batch_size": batch,
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99, 0.995]),
        "learning_rate": trial.suggest_float("learning_rate", 1e-5, 3e-3, log=True),
        "ent_coef": trial.suggest_float("ent_coef", 1e-8, 0.01, log=True),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "n_epochs": trial.suggest_categorical("n_epochs", [5, 10, 20]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "policy_kwargs": f"dict(net_arch=dict(pi={layers}, vf={layers}), "
                         f"log_std_init={log_std:.4f})",
    }


class TrialReporter(BaseCallback):
    """Reports each new ``learning.jsonl`` row to the trial; stops ``learn`` when pruned."""

    def __init__(self, trial: Any, run: Path) -> None:
        super().__init__()
        self.trial, self.path, self.seen, self.pruned = trial, run / "learning.jsonl", 0, False
        self.scores: list[float] = []

    def _on_step(self) -> bool:
        if not self.path.is_file():
            return True
        rows = [json.loads(x) for x in self.path.read_text(encoding="utf-8").splitlines()]
        for row in rows[self.seen:]:  # step = the evaluation's index (same in every trial)
            score = float(row["success_rate"]) + 1e-4 * float(row["mean_return"])
            self.scores.append(score)
            self.trial.report(score, len(self.scores))
            if self.trial.should_prune():
                self.pruned = True
        self.seen = len(rows)
        return not self.pruned


def _trial_yaml(cfg: TuneConfig, params: dict[str, Any], path: Path) -> None:
    entry = raw_entry("ppo", cfg.env_id, cfg.config) | params
    entry["n_timesteps"] = cfg.timesteps
    path.write_text(yaml.safe_dump({cfg.env_id: entry}, sort_keys=False), encoding="utf-8")


def _objective(cfg: TuneConfig) -> Any:
    import optuna

    def objective(trial: Any) -> float:
        run = Path(cfg.out) / f"trial_{trial.number:03d}"
        run.mkdir(parents=True, exist_ok=True)
        params = sample_ppo(trial)
        n_envs = int(raw_entry("ppo", cfg.env_id, cfg.config).get("n_envs", 1))
        # a minibatch no larger than the rollout (SB3 would truncate it)
        params["batch_size"] = min(params["batch_size"], params["n_steps"] * n_envs)
        _trial_yaml(cfg, params, run / "hyperparams.yml")
        freq = max(cfg.timesteps // cfg.n_evaluations, n_envs)
        tcfg = TrainConfig(algo="ppo", env_id=cfg.env_id, out=str(run / "run"),
                           timesteps=cfg.timesteps, config=str(run / "hyperparams.yml"),
                           env_kwargs=cfg.env_kwargs, eval_freq=freq,
                           eval_episodes=cfg.eval_episodes, checkpoint_freq=cfg.timesteps,
                           seed=cfg.seed, stop_below=cfg.stop_below, label="ppo (tune)")
        reporter = TrialReporter(trial, run / "run")
        train(tcfg, [reporter])
        if reporter.pruned:
            raise optuna.TrialPruned()
        if not reporter.scores:
            return float("-inf")
        return sum(reporter.scores[-2:]) / len(reporter.scores[-2:])
    return objective


def open_storage(path: str) -> Any:
    """The study storage of ``path``: SQLite for ``*.db``, else an Optuna journal file."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    if path.endswith(".db"):
        return optuna.storages.RDBStorage(f"sqlite:///{Path(path).resolve()}")
    return JournalStorage(JournalFileBackend(str(Path(path).resolve())))


def study_summary(study: Any) -> dict[str, Any]:
    """Best trial and every trial's state, value and parameters (JSON-able)."""
    trials = [{"number": t.number, "state": t.state.name, "value": t.value,
               "params": t.params, "last_step": t.last_step} for t in study.trials]
    done = [t for t in study.trials if t.state.name == "COMPLETE"]
    best = max(done, key=lambda t: t.value) if done else None
    return {"n_trials": len(trials),
            "n_complete": len(done),
            "n_pruned": sum(t["state"] == "PRUNED" for t in trials),
            "best": None if best is None else {"number": best.number, "value": best.value,
                                               "params": best.params},
            "trials": trials}


def tune(cfg: TuneConfig) -> dict[str, Any]:
    """Run (or resume) the study until ``cfg.n_trials`` trials have finished."""
    import optuna
    from optuna.trial import TrialState

    Path(cfg.out).mkdir(parents=True, exist_ok=True)
    study = optuna.create_study(
        study_name=cfg.study_name, storage=open_storage(cfg.storage), direction="maximize",
        load_if_exists=True, sampler=optuna.samplers.TPESampler(seed=cfg.seed),
        pruner=optuna.pruners.MedianPruner(n_startup_trials=cfg.n_startup_trials,
                                           n_warmup_steps=cfg.n_warmup_evaluations))
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        log.info("trial %d was left running by an earlier session: marked FAIL", t.number)
        study.tell(t.number, state=TrialState.FAIL)
    finished = (TrialState.COMPLETE, TrialState.PRUNED)
    left = cfg.n_trials - len(study.get_trials(deepcopy=False, states=finished))

    def save(study: Any, _trial: Any) -> None:
        write_json(Path(cfg.out) / "summary.json",
                   {"config": asdict(cfg)} | study_summary(study))

    if left > 0:
        study.optimize(_objective(cfg), n_trials=left, callbacks=[save],
                       catch=(ValueError,))
    save(study, None)
    return study_summary(study)


