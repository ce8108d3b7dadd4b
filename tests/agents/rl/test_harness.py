"""One evaluation harness for every policy: same records, same summary, spec errors."""

from __future__ import annotations

import json

import pytest

from agents.evaluation import REQUIRED_FIELDS, EvalSpec, episode_record, evaluate
from agents.policies import PolicySpecError, parse_policy, policy_kinds, register_policy
from agents.rl.train import train
from agents.summary import summarize_episodes

ENV_KW = (("n_boxes", 1), ("max_episode_steps", 30))


@pytest.fixture(scope="module")
def ppo_zip(tmp_path_factory):
    from pathlib import Path

    from agents.rl.train import TrainConfig

    out = tmp_path_factory.mktemp("ppo") / "run"
    cfg = TrainConfig(algo="ppo", env_id="ReloPush-Random-v0", out=str(out), timesteps=128,
                      config=str(Path(__file__).parent / "tiny.yml"), eval_freq=0)
    return train(cfg).model_path


def test_expert_model_and_random_records_have_the_same_fields(ppo_zip) -> None:
    records = {p: episode_record(EvalSpec("ReloPush-Random-v0", 1, policy=p, seed=7,
                                          env_kwargs=ENV_KW), 0)
               for p in ("expert", "random", f"ppo:{ppo_zip}")}
    keys = {p: list(r) for p, r in records.items()}
    assert keys["expert"] == keys["random"] == keys[f"ppo:{ppo_zip}"]
    assert tuple(keys["expert"][: len(REQUIRED_FIELDS)]) == REQUIRED_FIELDS
    for p, r in records.items():
        json.dumps(r, allow_nan=False)
        assert r["policy"] == p and r["env_id"] == "ReloPush-Random-v0" and r["seed"] == 7
        assert 0 < r["n_steps"] <= 30 and r["policy_time_s"] >= 0.0
    assert records["random"]["max_box_error_m"] is None  # no plan to deviate from
    # the same seed gives the same instance to every policy: identical start errors
    starts = {p: episode_record(EvalSpec("ReloPush-Random-v0", 1, policy=p, seed=7,
                                         env_kwargs=(("n_boxes", 1), ("max_episode_steps", 1))),
                                0)["final_position_errors_m"] for p in ("random", "expert")}
    assert starts["random"] == pytest.approx(starts["expert"], abs=0.05)


def test_random_policy_is_reproducible_and_summarised_like_the_expert() -> None:
    spec = EvalSpec("ReloPush-Random-v0", 2, policy="random", env_kwargs=ENV_KW)
    a, b = list(evaluate(spec)), list(evaluate(spec))
    assert [m.to_json() | {"wall_time_s": 0, "policy_time_s": 0} for m in a] == \
        [m.to_json() | {"wall_time_s": 0, "policy_time_s": 0} for m in b]
    s = summarize_episodes(a)
    assert s.n_episodes == 2 and s.n_planner_solved == 2


def test_bad_specs_name_the_problem(tmp_path) -> None:
    with pytest.raises(PolicySpecError, match="unknown policy 'bogus'"):
        parse_policy("bogus")
    with pytest.raises(PolicySpecError, match="not found"):
        parse_policy(f"sac:{tmp_path / 'none.zip'}")
    with pytest.raises(PolicySpecError, match="needs a model path"):
        parse_policy("ppo:")
    with pytest.raises(PolicySpecError, match="takes no argument"):
        parse_policy("random:3")
    with pytest.raises(ValueError, match="taken"):
        register_policy("expert", lambda arg: parse_policy("expert"))
    with pytest.raises(PolicySpecError):
        next(evaluate(EvalSpec("ReloPush-m3-v0", 1, policy="bogus")))


def test_a_registered_kind_is_evaluated_through_the_same_harness() -> None:
    if "always_stop" not in policy_kinds():
        from agents.policies import _RandomLoader

        class Stop:
            def predict(self, obs, state=None, episode_start=None, deterministic=True):
                import numpy as np

                return np.zeros(2, dtype=np.float32), None

        class Loader(_RandomLoader):
            def build(self, env, ctx):
                return Stop()

        register_policy("always_stop", lambda arg: Loader("always_stop"))
    rec = episode_record(EvalSpec("ReloPush-Random-v0", 1, policy="always_stop",
                                  env_kwargs=ENV_KW), 0)
    assert rec["driven_length_m"] == pytest.approx(0.0, abs=1e-6) and not rec["success"]
