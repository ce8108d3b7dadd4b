"""The Gymnasium / SB3 contract of every registered id and observation mode."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import relopush_gym
from relopush_gym.envs.config import ConfigError
from relopush_gym.sim.state import DriveCommand
from relopush_gym.tasks.instances import load_instances, paper_instance_path
from relopush_gym.tasks.scenario import Placement, Scenario

PAPER_IDS = sorted(relopush_gym.EPISODE_STEPS)
IDS = PAPER_IDS + sorted(relopush_gym.TASK_IDS)
MODES = ["state", "goal", "ego", "ego_goal", "pixels"]
GOAL_MODES = ("goal", "ego_goal")


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_without_warnings(env_id: str, mode: str) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(env_id, obs_mode=mode)
        check_env(env.unwrapped)  # also renders every declared mode through the spec
        env.reset(seed=0)  # the passive checker of gym.make, on its first reset and step
        env.step(env.action_space.sample())
        env.close()
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env_without_warnings(env_id: str, mode: str) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # SB3 calls compute_reward on the env it is given, which gym.make's wrappers do not
        # forward (HER itself uses get_wrapper_attr), so goal envs are checked unwrapped.
        env = gym.make(env_id, obs_mode=mode)
        sb3_checker.check_env(env.unwrapped if mode in GOAL_MODES else env, warn=True)
    assert [str(w.message) for w in caught] == []
    assert hasattr(env.unwrapped, "compute_reward") == (mode in GOAL_MODES)


@pytest.mark.parametrize("kwargs", [{"pixel_proprio": True}, {"pixel_crop": 2.0,
                                                               "pixel_scale": 48.0}])
@pytest.mark.parametrize("env_id", ["ReloPush-m3-v0", "ReloPush-Reach-v0"])
def test_pixel_variants_pass_both_checkers(env_id: str, kwargs: dict) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(env_id, obs_mode="pixels", **kwargs)
        check_env(env.unwrapped)
        sb3_checker.check_env(gym.make(env_id, obs_mode="pixels", **kwargs), warn=True)
    assert [str(w.message) for w in caught] == []


def test_registered_episode_limits_are_generous() -> None:
    for env_id in PAPER_IDS:
        assert gym.spec(env_id).max_episode_steps >= 3 * 2750  # 3x the paper's 275 s at 10 Hz
        assert gym.spec(env_id).entry_point == "relopush_gym.envs.registration:make_relopush_env"


def test_random_env_takes_a_box_count() -> None:
    env = gym.make("ReloPush-Random-v0", n_boxes=7)
    env.reset(seed=3)
    assert env.unwrapped.scenario.n_boxes == 7
    assert env.observation_space.shape == (6 + 8 * 7,)


def test_unknown_or_bad_kwargs_raise_config_error() -> None:
    with pytest.raises(ConfigError, match="unknown env kwargs"):
        gym.make("ReloPush-m3-v0", obs_mod="state")
    for bad in ({"obs_mode": "rgb"}, {"control_dt": 0.013}, {"physics_dt": 0.01},
                {"n_boxes": 0}, {"max_speed": float("nan")}, {"jitter": -1.0}):
        with pytest.raises(ConfigError):
            gym.make("ReloPush-Random-v0", **bad)
    with pytest.warns(UserWarning, match="render_mode"), pytest.raises(ConfigError):
        gym.make("ReloPush-m3-v0", render_mode="ansi")


def test_info_holds_only_numbers_bools_and_arrays() -> None:
    env = gym.make("ReloPush-m4-v0")
    _, info0 = env.reset(seed=1)
    _, reward, _, _, info = env.step(np.array([0.5, 0.0], dtype=np.float32))
    assert info0.keys() == info.keys()
    for key in ("is_success", "n_boxes_at_goal", "boxes_at_goal", "box_position_errors",
                "box_yaw_errors", "car_wall_contact", "bumper_contacts", "action_clipped",
                "boxes_in_tolerance", "boxes_settled", "box_speeds", "box_yaw_rates",
                "car_box_contacts", "physics_diverged",
                "reward_progress", "reward_success", "reward_approach", "reward_wall"):
        assert key in info
    for key, value in info.items():
        assert isinstance(value, (bool, int, float, np.ndarray)), (key, type(value))
    for key in ("boxes_at_goal", "box_position_errors", "box_yaw_errors", "bumper_contacts",
                "box_speeds", "car_box_contacts", "boxes_settled"):
        assert info[key].shape == (4,)
    terms = sum(v for k, v in info.items() if k.startswith("reward_"))
    assert reward == pytest.approx(terms)


def test_pixels_render_and_overlays() -> None:
    env = gym.make("ReloPush-m3-v0", obs_mode="pixels", render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (125, 96, 3) and obs.dtype == np.uint8
    frame = env.render()
    assert frame.shape == (520, 400, 3) and frame.dtype == np.uint8
    path = np.array([[0.5, 0.5, 0.0], [3.5, 4.5, 0.0]])
    env.unwrapped.set_overlays([path, (path[:, :2] + 0.2, (255, 0, 255))])
    with_paths = env.render()
    assert (with_paths != frame).any()
    assert ((with_paths == [255, 0, 255]).all(axis=-1)).any()
    env.unwrapped.set_overlays([])
    assert (env.render() == frame).all()
    for bad in ([np.zeros((3, 4))], [np.array([[0.0, np.nan]] * 2)],
                [(path, (300, 0, 0))], [(path, path)], ["abc"], [(path, "red")]):
        with pytest.raises(ValueError):
            env.unwrapped.set_overlays(bad)
    env.close()
    env.close()


def test_explicit_scenario_from_a_paper_instance() -> None:
    instance = load_instances(paper_instance_path("m3"))[17]
    env = gym.make("ReloPush-m3-v0")
    env.reset(seed=0, options={"scenario": instance})
    assert env.unwrapped.scenario == instance
    assert env.unwrapped.world_state.boxes[:, :2] == pytest.approx(instance.box_poses()[:, :2])
    blocker = load_instances(paper_instance_path("m2"))[0]
    env2 = gym.make("ReloPush-m2-v0")
    env2.reset(options={"scenario": blocker})
    goals = env2.unwrapped.scenario.goal_poses()
    assert (goals[:, :2] >= 0.075).all()  # corner goal d1 fitted inside the walls


def test_bad_reset_options_raise_and_keep_the_env_usable() -> None:
    env = gym.make("ReloPush-m3-v0")
    obs, _ = env.reset(seed=5)
    five = load_instances(paper_instance_path("m5"))[0]
    for bad in ({"scenario": five}, {"scenario": "m3"}, {"sceanrio": None}):
        with pytest.raises(ValueError):
            env.reset(options=bad)
    obs2, _ = env.reset(seed=5)
    assert (obs == obs2).all()


def _solved_scenario() -> Scenario:
    return Scenario(boxes=(Placement("b1", 1.0, 1.0), Placement("b2", 3.0, 4.0)),
                    goals=(Placement("d1", 1.03, 1.0, 0.1), Placement("d2", 3.0, 4.04)),
                    assignment=(("b1", "d1"), ("b2", "d2")), robot=(2.0, 2.5, 0.0))


def test_success_terminates_and_is_reported() -> None:
    env = gym.make("ReloPush-m2-v0")
    _, info = env.reset(options={"scenario": _solved_scenario()})
    assert info["is_success"] and info["n_boxes_at_goal"] == 2
    _, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
    assert terminated and not truncated and info["is_success"]
    assert info["reward_success"] == 50.0


def test_sparse_reward_is_minus_the_fraction_not_at_goal() -> None:
    env = gym.make("ReloPush-m2-v0", reward_type="sparse")
    _, info = env.reset(seed=0)
    _, reward, *_ = env.step(np.zeros(2, dtype=np.float32))
    assert reward == -1.0
    env.reset(options={"scenario": _solved_scenario()})
    _, reward, *_ = env.step(np.zeros(2, dtype=np.float32))
    assert reward == 0.0


@pytest.mark.parametrize("reward_type", ["dense", "sparse"])
def test_goal_mode_reward_equals_batched_compute_reward(reward_type: str) -> None:
    env = gym.make("ReloPush-m5-v0", obs_mode="goal", reward_type=reward_type)
    obs, _ = env.reset(seed=2)
    achieved, desired, rewards = [], [], []
    rng = np.random.default_rng(0)
    for _ in range(40):
        obs, reward, _, _, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        assert reward == env.unwrapped.compute_reward(obs["achieved_goal"],
                                                      obs["desired_goal"], info)
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        rewards.append(reward)
    batch = env.unwrapped.compute_reward(np.array(achieved), np.array(desired), [{}] * 40)
    assert batch.shape == (40,) and (batch == np.array(rewards)).all()
    goals = np.array(achieved)
    goals[:, 4::5] = 1.0  # a desired goal is always settled
    settled = np.array(achieved)[:, 4::5].all(axis=1)
    relabelled = env.unwrapped.compute_reward(np.array(achieved), goals, None)
    best = 50.0 if reward_type == "dense" else 0.0
    assert (relabelled[settled] == best).all()  # achieved == desired and settled: solved
    assert (relabelled[~settled] < best).all()  # a moving or touched box does not count


def test_yaw_is_symmetric_mod_90_degrees() -> None:
    env = gym.make("ReloPush-m2-v0")
    env.reset(seed=0)
    base = env.unwrapped.world_state.boxes[0].copy()
    env.unwrapped.displace_box(0, base + [0.0, 0.0, np.pi / 2])
    _, _, _, _, info_a = env.step(np.zeros(2, dtype=np.float32))
    env.unwrapped.displace_box(0, base)
    _, _, _, _, info_b = env.step(np.zeros(2, dtype=np.float32))
    assert info_a["box_yaw_errors"][0] == pytest.approx(info_b["box_yaw_errors"][0], abs=1e-6)


def test_displace_box_hook_validates() -> None:
    env = gym.make("ReloPush-m3-v0")
    env.reset(seed=0)
    env.unwrapped.displace_box(1, np.array([3.0, 4.8, 0.2]))
    assert env.unwrapped.world_state.boxes[1].tolist() == pytest.approx([3.0, 4.8, 0.2])
    with pytest.raises(ValueError):
        env.unwrapped.displace_box(1, np.array([3.0, 5.2, 0.0]))
    with pytest.raises(ValueError):
        env.unwrapped.displace_box(0, np.array([np.inf, 1.0, 0.0]))


def test_drive_command_is_the_action_mapping() -> None:
    env = gym.make("ReloPush-m3-v0")
    car = env.unwrapped.car
    cmd = DriveCommand(0.5, -0.2)
    a = cmd.to_action(car)
    assert a.dtype == np.float32 and a.tolist() == pytest.approx([0.5, -0.2 / 0.45])
    back = DriveCommand.from_action(a, car)
    assert back.speed == pytest.approx(0.5) and back.steer == pytest.approx(-0.2, abs=1e-7)


def test_time_limit_truncates() -> None:
    env = gym.make("ReloPush-m3-v0", max_episode_steps=5)
    env.reset(seed=0)
    flags = [env.step(np.zeros(2, dtype=np.float32))[3] for _ in range(5)]
    assert flags == [False] * 4 + [True]


@pytest.mark.parametrize("env_id,mode", [("ReloPush-m2-v0", "goal"),
                                         ("ReloPush-Reach-v0", "ego_goal")])
def test_goal_mode_trains_with_sb3_her(env_id: str, mode: str) -> None:
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3 import HerReplayBuffer

    env = gym.make(env_id, obs_mode=mode, reward_type="sparse", max_episode_steps=20)
    model = sb3.SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                    replay_buffer_kwargs={"n_sampled_goal": 4,
                                          "goal_selection_strategy": "future"},
                    learning_starts=40, batch_size=16, seed=0, device="cpu",
                    policy_kwargs={"net_arch": [16, 16]})
    model.learn(total_timesteps=50)  # 10 gradient steps on HER-relabelled batches
    action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
    assert env.action_space.contains(action)


def test_human_mode_draws_to_a_window_headless() -> None:
    env = gym.make("ReloPush-m2-v0", render_mode="human")  # SDL dummy driver in conftest
    env.reset(seed=0)
    env.step(np.array([0.5, 0.0], dtype=np.float32))
    assert env.render() is None
    env.close()
    env.close()


def test_workspace_size_kwargs() -> None:
    env = gym.make("ReloPush-Random-v0", n_boxes=4, workspace_width=6.0, workspace_height=3.0)
    obs, _ = env.reset(seed=0)
    assert env.unwrapped.scenario.workspace.width == 6.0
    assert env.observation_space.high[0] == pytest.approx(6.1)
    assert env.observation_space.contains(obs)
    small = gym.make("ReloPush-m3-v0", workspace_width=3.0)
    with pytest.raises(ValueError):  # the paper layout's goals would not fit
        small.reset(seed=0)
