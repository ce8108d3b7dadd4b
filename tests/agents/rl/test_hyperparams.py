"""The shipped zoo-format YAML files: read by agents.rl and by rl_zoo3 alike."""

from __future__ import annotations

import argparse
import inspect

import pytest
import yaml

from agents.rl.algos import ALGO_NAMES, algo_class
from agents.rl.hyperparams import HyperparamError, default_config_path, load_hyperparams


def _entries(algo: str) -> list[str]:
    with open(default_config_path(algo), encoding="utf-8") as f:
        return list(yaml.safe_load(f))


@pytest.mark.parametrize("algo", ALGO_NAMES)
def test_every_entry_loads_with_constructor_arguments_only(algo) -> None:
    params = set(inspect.signature(algo_class(algo).__init__).parameters)
    for env_id in _entries(algo):
        hp = load_hyperparams(algo, env_id)
        assert hp.n_envs >= 1 and hp.n_timesteps > 0
        assert set(hp.algo_kwargs) <= params, env_id
        # the env's shaping is gamma * Phi' - Phi with its `discount`: either the learner's
        # gamma (policy-invariant) or 1.0 (plus a dense distance penalty; docs/rl.md)
        assert hp.env_kwargs.get("discount", 0.99) in (hp.algo_kwargs.get("gamma", 0.99), 1.0)


@pytest.mark.parametrize("algo", ALGO_NAMES)
def test_rl_zoo3_reads_the_shipped_files(tmp_path, algo) -> None:
    exp_manager = pytest.importorskip("rl_zoo3.exp_manager")
    import gymnasium as gym

    import relopush_gym  # noqa: F401

    params = set(inspect.signature(algo_class(algo).__init__).parameters)
    checked = 0
    for env_id in _entries(algo):
        if env_id not in gym.registry:  # the zoo looks the id up (Push ids: once registered)
            continue
        checked += 1
        mgr = exp_manager.ExperimentManager(argparse.Namespace(), algo, env_id, str(tmp_path),
                                            config=str(default_config_path(algo)), verbose=0)
        hyperparams, _ = mgr.read_hyperparameters()
        kwargs, *_ = mgr._preprocess_hyperparams(hyperparams)
        ours = load_hyperparams(algo, env_id)
        assert set(kwargs) - {"policy"} == set(ours.algo_kwargs) and set(kwargs) <= params
        assert mgr.env_kwargs == ours.env_kwargs and mgr.n_envs == ours.n_envs
        assert mgr.normalize == (ours.normalize is not None)
    assert checked >= 3


def test_bad_files_and_entries_are_named(tmp_path) -> None:
    with pytest.raises(HyperparamError, match="not found"):
        load_hyperparams("ppo", "ReloPush-Push1-v0", tmp_path / "missing.yml")
    bad = tmp_path / "bad.yml"
    bad.write_text("ReloPush-m3-v0:\n  policy_kwargs: \"dict(net_arch=[64,\"\n")
    with pytest.raises(HyperparamError, match="policy_kwargs"):
        load_hyperparams("ppo", "ReloPush-m3-v0", bad)
    with pytest.raises(HyperparamError, match="no entry for ReloPush-m8-v0"):
        load_hyperparams("ppo", "ReloPush-m8-v0", bad)
