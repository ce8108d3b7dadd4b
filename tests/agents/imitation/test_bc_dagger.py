"""BC lowers its loss and saves an SB3-loadable policy; one tiny DAgger round runs."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import minari
import numpy as np
import pytest
from stable_baselines3 import PPO

from agents.datasets.collect import CollectSpec, collect, merge
from agents.datasets.replay import episode_metadata
from agents.evaluation import run_episode
from agents.imitation.bc import BCConfig, make_policy, policy_kwargs, train_bc
from agents.imitation.dagger import DAggerConfig, dagger_round
from agents.imitation.data import load_datasets
from agents.imitation.labeller import ExpertLabeller
from agents.imitation.pipeline import ImitateSpec, dagger_dataset_id, run_dagger
from agents.imitation.policy import LearnedPolicy, load_policy, save_policy
from agents.imitation.takeover import TakeoverConfig

ID = "relopush/random1/expert-v0"
KW = {"n_boxes": 1}


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("minari")
    spec = CollectSpec("ReloPush-Random-v0", 2, ID, str(path), env_kwargs=(("n_boxes", 1),))
    list(collect(spec))
    merge(spec)
    return path


def _env(**extra: int) -> gym.Env:
    return gym.make("ReloPush-Random-v0", **KW, **extra)


def test_bc_lowers_its_loss_and_saves_a_policy_sb3_loads(root: Path, tmp_path: Path) -> None:
    demos = load_datasets(root, [ID])
    assert demos.n_episodes == 2 and len(demos) > 100
    env = _env(max_episode_steps=20)
    cfg = BCConfig(epochs=6, batch_size=64, val_fraction=0.0, hidden=(64, 64))
    policy = make_policy(env.observation_space, env.action_space, cfg)
    history = train_bc(policy, demos, cfg)
    assert history.train_loss[-1] < 0.5 * history.train_loss[0]
    path = save_policy(policy, tmp_path / "bc.zip", policy_kwargs(cfg), {"n": len(demos)})
    model = PPO.load(path)
    obs, _ = env.reset(seed=3)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
    np.testing.assert_allclose(action, load_policy(path).predict(obs, deterministic=True)[0])
    metrics = run_episode(env, LearnedPolicy(model), seed=3).metrics  # type: ignore[arg-type]
    assert metrics.n_steps == 20 and metrics.n_replans == 0


def test_labeller_counts_plans_and_reuses_them(root: Path) -> None:
    env = _env()
    labeller = ExpertLabeller(env)
    env.reset(seed=1)
    first = True
    for _ in range(30):
        env.step(labeller.label(episode_start=first))
        first = False
    cost = labeller.cost
    assert cost.labels == 30 and cost.plans == 1 and cost.plans_per_second > 0
    labeller.controller.start_here()  # a plan from where the car is now: one more plan
    labeller.label()
    assert labeller.cost.plans == 2 and labeller.controller.plan is not None


def test_labels_of_a_replan_in_progress_are_not_for_learning() -> None:
    """While a re-plan waits for a moving box to settle, the labeller's stops are invalid."""
    env = gym.make("ReloPush-Push1-v0")
    env.reset(seed=7)
    labeller = ExpertLabeller(env)
    base, first = env.unwrapped, True
    for _ in range(30):
        env.step(labeller.label(episode_start=first))
        first = False
    assert labeller.valid
    labeller.controller.replan("requested")
    seen = []
    for k in range(40):
        if k < 5:  # the box keeps moving for 5 steps: the re-plan has to wait
            box = base.world_state.boxes[0] + np.array([0.01, 0.0, 0.0])
            base.displace_box(0, box)
        action = labeller.label()
        seen.append((labeller.controller.replanning, labeller.valid))
        assert not (labeller.controller.replanning and labeller.valid)
        env.step(action)
    assert any(w for w, _ in seen), "the re-plan never waited"
    assert seen[-1] == (False, True)  # planned again: labels count once more


def test_one_dagger_round_aggregates_expert_labels(root: Path) -> None:
    demos = load_datasets(root, [ID])
    env = _env()
    cfg = DAggerConfig(rounds=1, episodes_per_round=1, max_steps=25, beta0=0.5,
                       bc=BCConfig(epochs=1, batch_size=64, hidden=(32,), val_fraction=0.0))
    policy = make_policy(env.observation_space, env.action_space, cfg.bc)
    grown, result = dagger_round(0, policy, demos, _env, cfg)
    (ro,) = result.rollouts
    assert ro.recorder.n_steps == 25 and 0 < ro.expert_steps < 25
    assert len(grown) == len(demos) + int(ro.valid.sum())
    assert result.cost.labels == 25 and result.cost.plans >= 1
    assert len(result.history.train_loss) == 1


def test_run_dagger_stores_rounds_as_a_minari_dataset(root: Path, tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    spec = ImitateSpec(str(root), (ID,), str(tmp_path),
                       bc=BCConfig(epochs=1, hidden=(32,), val_fraction=0.0),
                       dagger=DAggerConfig(rounds=1, episodes_per_round=2, max_steps=15,
                                           bc=BCConfig(epochs=1, hidden=(32,))))
    path, info = run_dagger(spec)
    assert path.name == "dagger_ReloPush-Random-v0.zip" and PPO.load(path) is not None
    assert info["rounds"][0]["labels"] == 30
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    ds = minari.load_dataset(dagger_dataset_id(ID))
    assert ds.total_episodes == 2 and ds.total_steps == 30
    md = episode_metadata(ds, 1)
    assert md["source"] == "dagger" and md["round"] == 0 and md["beta"] == 0.5
    assert md["mixing"] == "step" and md["switch_step"] == 0


def test_shipped_m3_policy_solves_a_paper_instance_in_physics() -> None:
    from agents.evaluation import EvalSpec, episode_record
    from relopush_gym.tasks.instances import resolve_instance_file

    path = Path(__file__).resolve().parents[3] / "agents" / "zoo" / "bc_ReloPush-m3-v0.zip"
    env = gym.make("ReloPush-m3-v0")
    obs, _ = env.reset(seed=0)
    action, _ = PPO.load(path).predict(obs, deterministic=True)
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
    env.close()
    # Paper m3 instance 0 (of the 94 of 100 it solves, docs/imitation.md): all three boxes
    # delivered, in about the expert's 530 steps.
    spec = EvalSpec(env_id="ReloPush-m3-v0", n_episodes=1, policy=f"bc:{path}",
                    instances=str(resolve_instance_file("m3")),
                    env_kwargs=(("max_episode_steps", 1200),))
    record = episode_record(spec, 0)
    assert record["success"] and record["n_steps"] < 700


def test_run_bc_ensemble_keeps_and_reuses_its_members(root: Path, tmp_path: Path) -> None:
    from agents.imitation.ensemble import EnsemblePolicy
    from agents.imitation.pipeline import run_bc

    spec = ImitateSpec(str(root), (ID,), str(tmp_path), BCConfig(epochs=1, hidden=(16,),
                                                                 val_fraction=0.0),
                       ensemble=2)
    path, info = run_bc(spec)
    members = sorted(tmp_path.glob("members/*/bc_*.zip"))
    assert [p.parent.name for p in members] == ["0", "1"]
    assert [r["bc"]["seed"] for r in info["ensemble"]] == [0, 1]
    assert isinstance(load_policy(path), EnsemblePolicy)
    stamps = [p.stat().st_mtime_ns for p in members]
    run_bc(spec)  # a rerun (after a stop) reuses the finished members
    assert [p.stat().st_mtime_ns for p in members] == stamps
    other = ImitateSpec(str(root), (ID,), str(tmp_path), BCConfig(epochs=2, hidden=(16,),
                                                                  val_fraction=0.0),
                        ensemble=2)
    with pytest.raises(ValueError, match="other data or settings"):
        run_bc(other)  # ... but not members trained with other settings


def test_evaluation_reloads_a_policy_file_that_was_overwritten(tmp_path: Path) -> None:
    """DAgger saves every round to one path: each evaluation must see that round's weights."""
    from agents.imitation.policy import LearnedEval, _cached_policy, evaluate_learned

    env = _env()
    path = tmp_path / "dagger_ReloPush-Random-v0.zip"
    weights = []
    for seed in (0, 1):
        cfg = BCConfig(hidden=(8,), seed=seed)
        save_policy(make_policy(env.observation_space, env.action_space, cfg), path,
                    policy_kwargs(cfg), {})
        loaded = _cached_policy(str(path))
        weights.append(loaded.action_net.weight.detach().numpy().copy())
        (m,) = evaluate_learned(LearnedEval(str(path), "ReloPush-Random-v0", 1,
                                            env_kwargs=(("max_episode_steps", 3),
                                                        ("n_boxes", 1)), algo="dagger"))
        assert m.policy == f"dagger:{path}" and m.n_steps == 3
    assert not np.allclose(weights[0], weights[1])


def test_imitate_cli_trains_saves_and_evaluates(root: Path, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    from scripts.cli import main

    out = tmp_path / "out"
    assert main(["imitate", "--algo", "bc", "--root", str(root), "--dataset", ID, "--out",
                 str(out), "--epochs", "2", "--batch-size", "64", "--hidden", "32,32",
                 "--eval-episodes", "2", "--eval-seed", "5", "--eval-max-steps", "5"]) == 0
    captured = capsys.readouterr()
    zip_path = out / "bc_ReloPush-Random-v0.zip"
    assert f"saved {zip_path}" in captured.out and "final validation MSE" in captured.out
    assert "/2 successful" in captured.out and "bc: 2/2 epochs done" in captured.err
    records = (out / "bc_ReloPush-Random-v0.eval.jsonl").read_text().splitlines()
    assert len(records) == 2 and load_policy(zip_path) is not None


def test_a_takeover_round_stores_the_experts_part_from_the_switch_on(root: Path) -> None:
    """The learner drives to a switch, the expert plans from there and its part is kept."""
    demos = load_datasets(root, [ID])
    cfg = DAggerConfig(rounds=1, episodes_per_round=2, mixing="takeover", retrain=True,
                       takeover=TakeoverConfig(success_switches=1, failure_switches=4),
                       bc=BCConfig(epochs=1, batch_size=64, hidden=(32,), val_fraction=0.0))
    env = _env()
    policy = make_policy(env.observation_space, env.action_space, cfg.bc)
    grown, result = dagger_round(0, policy, demos, lambda: _env(max_episode_steps=1500), cfg)
    assert result.rollout_success == 0.0 and result.rollouts  # an untrained learner
    for ro in result.rollouts:
        rec = ro.recorder
        assert ro.success and rec.n_steps == ro.expert_steps and ro.valid.all()
        # the record starts where the learner left the car, not at the reset
        start, _ = env.reset(seed=ro.seed)
        assert np.allclose(rec.observations[0], start) == (ro.switch == 0)
        assert rec.terminations[-1]
    assert len(grown) == len(demos) + sum(ro.expert_steps for ro in result.rollouts)
    assert result.cost.plans >= len(result.rollouts) and result.cost.labels > 0
