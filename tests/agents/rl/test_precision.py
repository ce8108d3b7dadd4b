"""The precision curriculum on one env, the policy-side stop, honest policy names."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import relopush_gym  # noqa: F401
from agents.policies import PolicySpecError, SB3Policy, parse_policy
from agents.rl.actions import StopBelow, stop_action
from agents.rl.curriculum import Stage, train_curriculum
from agents.rl.curriculum_resume import resume_curriculum
from agents.rl.train import TrainConfig

HERE = Path(__file__).parent


def test_stop_action_zeroes_only_small_speed_commands() -> None:
    a = np.array([[0.05, 0.3], [-0.2, 0.05], [-0.099, -1.0]], dtype=np.float32)
    out = stop_action(a, 0.1)
    assert np.allclose(out, [[0.0, 0.3], [-0.2, 0.05], [0.0, -1.0]])
    assert a[0, 0] == pytest.approx(0.05)  # the input is not modified
    assert np.array_equal(stop_action(a, 0.0), a)
    env = StopBelow(gym.make("ReloPush-Reach-v0", obs_mode="ego"), 0.1)
    assert env.action(np.array([0.09, 0.5])).tolist() == pytest.approx([0.0, 0.5])
    with pytest.raises(ValueError, match="stop_below"):
        StopBelow(env, 1.5)


class _Const:
    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.array([0.05, 0.2], dtype=np.float32), None


def test_sb3_policy_applies_the_stop_it_was_trained_with() -> None:
    assert SB3Policy(_Const()).predict(None)[0].tolist() == pytest.approx([0.05, 0.2])
    assert SB3Policy(_Const(), stop_below=0.1).predict(None)[0].tolist() == \
        pytest.approx([0.0, 0.2])


def test_precision_curriculum_trains_one_unpadded_model_and_records_it(tmp_path) -> None:
    cfg = TrainConfig(algo="ppo", env_id="ReloPush-Reach-v0", out=str(tmp_path / "run"),
                      timesteps=384, config=str(HERE / "tiny.yml"), eval_freq=128,
                      eval_episodes=1, checkpoint_freq=128, stop_below=0.1)
    stages = (Stage("ReloPush-Reach-v0", 128, {"position_tolerance": 0.3, "rest_speed": 10.0}),
              Stage("ReloPush-Reach-v0", 1000, {}, gated=False))
    # threshold 0: the first stage is passed once its window of 2 episodes is complete
    report = train_curriculum(cfg, stages, threshold=0.0, window=2)
    first, last = report["results"]
    assert first["promoted"] and last["start"] == first["end"]
    assert 384 <= last["end"] < 384 + 128  # the cap, rounded up to whole rollouts
    run = tmp_path / "run"
    meta = json.loads((run / "model.json").read_text())
    assert meta["origin"] == "scratch" and meta["stop_below"] == 0.1
    assert "position_tolerance" not in meta["env_kwargs"]  # the target's, default test
    assert meta["curriculum"]["results"] == report["results"]
    assert [s["gated"] for s in meta["curriculum"]["stages"]] == [True, False]
    loader = parse_policy(f"ppo:{run / 'model.zip'}")
    env = gym.make("ReloPush-Reach-v0", **loader.env_kwargs)
    policy = loader.build(env, None)  # type: ignore[arg-type]
    assert isinstance(policy, SB3Policy) and policy.stop_below == 0.1
    obs, _ = env.reset(seed=0)
    assert obs.shape == (10,)  # not padded: one env id in every stage
    rows = [json.loads(x) for x in (run / "learning.jsonl").read_text().splitlines()]
    assert rows and {r["stage"].split(":")[0] for r in rows} <= {"0", "1"}
    # a resumed session continues the last stage (the target test) and says so
    resumed = resume_curriculum(run, 640)
    assert resumed.num_timesteps >= 640
    report = json.loads((run / "curriculum.json").read_text())
    assert report["results"][-1]["end"] == resumed.num_timesteps
    assert report["results"][-1]["resumed_from"] == [last["end"]]
    meta = json.loads((run / "model.json").read_text())
    assert meta["curriculum"] == report and meta["stop_below"] == 0.1
    rows = [json.loads(x) for x in (run / "learning.jsonl").read_text().splitlines()]
    assert rows[-1]["stage"] == "1:ReloPush-Reach-v0"
    # ... or starts a new last stage (a stricter training test); evaluation stays default
    stricter = {"position_tolerance": 0.03, "yaw_tolerance": 0.1}
    again = resume_curriculum(run, 900, stricter)
    report = json.loads((run / "curriculum.json").read_text())
    assert len(report["stages"]) == 3 and report["stages"][2]["env_kwargs"] == stricter
    assert report["results"][2]["start"] == resumed.num_timesteps
    assert report["results"][2]["end"] == again.num_timesteps >= 900
    meta = json.loads((run / "model.json").read_text())
    assert "position_tolerance" not in meta["env_kwargs"] and meta["curriculum"] == report
    rows = [json.loads(x) for x in (run / "learning.jsonl").read_text().splitlines()]
    assert rows[-1]["stage"] == "2:ReloPush-Reach-v0"


def test_a_curriculum_resumes_in_the_stage_it_was_stopped_in(tmp_path) -> None:
    cfg = TrainConfig(algo="ppo", env_id="ReloPush-Reach-v0", out=str(tmp_path / "run"),
                      timesteps=256, config=str(HERE / "tiny.yml"), eval_freq=0,
                      checkpoint_freq=128)
    stages = (Stage("ReloPush-Reach-v0", 100_000, {"rest_speed": 10.0}),
              Stage("ReloPush-Reach-v0", 1000, {}, gated=False))
    run = tmp_path / "run"
    # the total cap (256) ends the session inside stage 0, which is not passed (threshold 2)
    first = train_curriculum(cfg, stages, threshold=2.0, window=2)["results"]
    assert len(first) == 1 and first[0]["stopped_by"] == "cap" and not first[0]["promoted"]
    resumed = resume_curriculum(run, 512)
    report = json.loads((run / "curriculum.json").read_text())
    assert [r["stage"] for r in report["results"]] == [0]  # still stage 0, its gate closed
    assert report["results"][0]["end"] == resumed.num_timesteps >= 512
    assert report["results"][0]["resumed_from"] == [first[0]["end"]]
    # a session killed inside a stage leaves no result for it: the checkpoint says where
    report["results"] = []
    (run / "curriculum.json").write_text(json.dumps(report))
    again = resume_curriculum(run, 640)
    report = json.loads((run / "curriculum.json").read_text())
    assert report["results"][0]["stage"] == 0 and report["results"][0]["start"] == 0
    assert report["results"][0]["end"] == again.num_timesteps >= 640


def test_a_stage_that_spent_its_budget_without_passing_is_not_resumed(tmp_path) -> None:
    cfg = TrainConfig(algo="ppo", env_id="ReloPush-Reach-v0", out=str(tmp_path / "run"),
                      config=str(HERE / "tiny.yml"), eval_freq=0, checkpoint_freq=128)
    stages = (Stage("ReloPush-Reach-v0", 128, {"rest_speed": 10.0}),
              Stage("ReloPush-Reach-v0", 1000, {}, gated=False))
    assert train_curriculum(cfg, stages, 2.0, 2)["results"][0]["stopped_by"] == "budget"
    with pytest.raises(ValueError, match="without passing"):
        resume_curriculum(tmp_path / "run", 1000)


def _fake_model(path: Path, meta: dict) -> Path:
    path.write_bytes(b"")
    path.with_suffix(".json").write_text(json.dumps(meta))
    return path


def test_policy_kinds_state_the_training_origin(tmp_path) -> None:
    tuned = _fake_model(tmp_path / "bcppo_X.zip", {"algo": "ppo", "origin": "bc-finetune"})
    old = _fake_model(tmp_path / "old.zip", {"algo": "ppo", "init": {"algo": "bc"}})
    scratch = _fake_model(tmp_path / "ppo_Y.zip", {"algo": "ppo", "origin": "scratch"})
    bc = _fake_model(tmp_path / "bc_Z.zip", {"algo": "bc"})
    for model in (tuned, old):
        with pytest.raises(PolicySpecError, match="name it bcppo:"):
            parse_policy(f"ppo:{model}")
        assert parse_policy(f"bcppo:{model}").spec == f"bcppo:{model}"
    with pytest.raises(PolicySpecError, match="origin is 'scratch'; name it ppo:"):
        parse_policy(f"bcppo:{scratch}")
    with pytest.raises(PolicySpecError, match="name it bc:"):
        parse_policy(f"ppo:{bc}")
    assert parse_policy(f"bc:{bc}").spec == f"bc:{bc}"
    # the old name of a renamed model does not resolve, and the error names the new one
    with pytest.raises(PolicySpecError, match="bcppo:.*bcppo_X.zip"):
        parse_policy(f"ppo:{tmp_path / 'ppo_X.zip'}")
