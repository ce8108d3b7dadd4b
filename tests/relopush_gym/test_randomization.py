"""Noise and domain randomization: off by default, seeded, bounded, and exact where promised."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import relopush_gym  # noqa: F401
from relopush_gym.envs.config import ConfigError, EnvConfig
from relopush_gym.envs.state_source import EnvStateSource
from relopush_gym.sim.physics import PhysicsParams, PushWorld
from relopush_gym.sim.randomization import PRESETS, VESC_DEADBAND, CommandDelay, Randomization
from relopush_gym.sim.state import DriveCommand
from relopush_gym.tasks.scenario import Placement, Scenario

OFF = {"position_noise": 0.0, "yaw_noise": 0.0, "action_latency": 0, "vesc_deadband": False,
       "noisy_state_source": False}
PRESET = {"randomization": "real_robot"}


def _actions(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(-1, 1, (n // 5 + 1, 2)), 5, axis=0)[:n].astype(np.float32)


def _rollout(env: gym.Env, seed: int, actions: np.ndarray) -> list[tuple]:
    out: list[tuple] = [env.reset(seed=seed)]
    out += [env.step(a) for a in actions]
    return out


def test_defaults_are_off_and_bit_identical_to_the_bare_world() -> None:
    assert EnvConfig().randomization_settings == Randomization()
    actions = _actions(300)
    plain = gym.make("ReloPush-m3-v0")
    explicit = gym.make("ReloPush-m3-v0", **OFF)
    assert data_equivalence(_rollout(plain, 4, actions), _rollout(explicit, 4, actions),
                            exact=True)
    # The env adds nothing to the physics when off: drive a bare PushWorld the same way.
    plain.reset(seed=4)
    world = PushWorld(plain.unwrapped.scenario, PhysicsParams())
    car = plain.unwrapped.car
    for a in actions:
        plain.step(a)
        world.step(DriveCommand.from_action(a, car), plain.unwrapped.config.substeps)
    assert (world.state().as_vector() == plain.unwrapped.world_state.as_vector()).all()


def test_materials_are_sampled_per_episode_within_bounds() -> None:
    env = gym.make("ReloPush-m8-v0", **PRESET)
    r = PRESETS["real_robot"]
    assert r.floor_friction and r.bumper_friction and r.box_mass
    seen = []
    for seed in range(30):
        env.reset(seed=seed)
        m = env.unwrapped._world.materials
        assert ((r.box_mass[0] <= m.mass) & (m.mass <= r.box_mass[1])).all()
        assert ((r.floor_friction[0] <= m.floor_friction)
                & (m.floor_friction <= r.floor_friction[1])).all()
        assert r.bumper_friction[0] <= m.bumper_friction <= r.bumper_friction[1]
        seen.append(m.mass.copy())
    masses = np.array(seen)
    assert len(np.unique(masses)) == masses.size  # per box and per episode
    assert masses.min() < 0.41 and masses.max() > 0.47  # the range is really covered


def test_same_seed_gives_the_same_sample_and_noise() -> None:
    a, b = gym.make("ReloPush-m6-v0", **PRESET), gym.make("ReloPush-m6-v0", **PRESET)
    actions = _actions(50, seed=3)
    ra, rb = _rollout(a, 11, actions), _rollout(b, 11, actions)
    assert data_equivalence(ra, rb, exact=True)
    ma, mb = a.unwrapped._world.materials, b.unwrapped._world.materials
    assert (ma.mass == mb.mass).all() and ma.bumper_friction == mb.bumper_friction
    rc = _rollout(a, 12, actions)
    assert not data_equivalence(ra, rc, exact=True)


def test_the_layout_does_not_depend_on_the_randomization() -> None:
    """Materials are drawn after the scenario: same seed, same layout."""
    a, b = gym.make("ReloPush-m5-v0"), gym.make("ReloPush-m5-v0", **PRESET)
    a.reset(seed=8)
    b.reset(seed=8)
    assert a.unwrapped.scenario == b.unwrapped.scenario


@pytest.mark.parametrize("k", [1, 3])
def test_latency_delays_every_action_by_exactly_k_steps(k: int) -> None:
    actions = _actions(120, seed=k)
    late = gym.make("ReloPush-m3-v0", action_latency=k)
    now = gym.make("ReloPush-m3-v0")
    shifted = np.vstack([np.zeros((k, 2), np.float32), actions[:-k]])
    _rollout(late, 2, actions)
    _rollout(now, 2, shifted)
    assert (late.unwrapped.world_state.as_vector() == now.unwrapped.world_state.as_vector()).all()


def test_command_delay_is_a_fifo() -> None:
    d = CommandDelay(2)
    out = [d.push(DriveCommand(float(i), 0.0)).speed for i in range(1, 6)]
    assert out == [0.0, 0.0, 1.0, 2.0, 3.0]
    assert CommandDelay(0).push(DriveCommand(0.3, 0.1)) == DriveCommand(0.3, 0.1)


@pytest.mark.parametrize(("command", "expected"), [(0.5, 0.5), (0.3, 0.3), (0.2, 0.263),
                                                   (0.06, 0.263), (0.04, 0.0), (-0.1, -0.263),
                                                   (-0.4, -0.4)])
def test_vesc_deadband_rule(command: float, expected: float) -> None:
    """|v| < 0.05 -> 0; 0.05 <= |v| < 0.257 -> 0.263 sign(v); otherwise unchanged."""
    sc = Scenario(boxes=(Placement("b1", 3.5, 4.5),), goals=(Placement("d1", 0.5, 0.5),),
                  assignment=(("b1", "d1"),), robot=(2.0, 1.0, math.pi / 2))
    world = PushWorld(sc, PhysicsParams(speed_deadband=VESC_DEADBAND))
    for _ in range(10):
        world.step(DriveCommand(command, 0.0), 20)
    assert world.state().speed == pytest.approx(expected, abs=2e-3)
    zero, bump, bump_to = VESC_DEADBAND
    assert (zero, round(bump, 3), round(bump_to, 3)) == (0.05, 0.257, 0.263)


def test_pose_noise_reaches_observations_but_not_the_world() -> None:
    env = gym.make("ReloPush-m8-v0", position_noise=0.01, yaw_noise=0.02)
    quiet = gym.make("ReloPush-m8-v0")
    obs, _ = env.reset(seed=1)
    quiet_obs, _ = quiet.reset(seed=1)
    base = env.unwrapped
    assert (base.world_state.as_vector() == quiet.unwrapped.world_state.as_vector()).all()
    diffs = []
    for a in _actions(200, seed=1):
        obs, reward, *_ = env.step(a)
        quiet_obs, quiet_reward, *_ = quiet.step(a)
        assert reward == quiet_reward  # rewards and success come from the true state
        d = base.observed_state.boxes - base.world_state.boxes
        diffs.append(d)
    d = np.array(diffs)
    assert np.std(d[..., :2]) == pytest.approx(0.01, rel=0.1)
    assert np.std(d[..., 2]) == pytest.approx(0.02, rel=0.1)
    assert (obs[:2] == base.observed_state.robot[:2].astype(np.float32)).all()
    assert EnvStateSource(env).world_state is base.world_state  # the expert reads the truth


def test_noisy_state_source_flag_shows_the_expert_the_noisy_poses() -> None:
    env = gym.make("ReloPush-m3-v0", position_noise=0.01, noisy_state_source=True)
    env.reset(seed=0)
    src = EnvStateSource(env)
    assert src.world_state is env.unwrapped.observed_state
    assert not (src.world_state.boxes == env.unwrapped.world_state.boxes).all()


@pytest.mark.parametrize("mode", ["state", "goal"])
def test_check_env_is_clean_with_the_preset(mode: str) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make("ReloPush-m3-v0", obs_mode=mode, **PRESET)
        check_env(env.unwrapped, skip_render_check=True)
        sb3_checker.check_env(env.unwrapped if mode == "goal" else env, warn=True)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("bad", [{"randomization": "sim2real"}, {"box_mass_range": [0.5, 0.3]},
                                 {"floor_friction_range": [0.0, 0.4]},
                                 {"bumper_friction_range": "0.7"}, {"position_noise": -0.01},
                                 {"yaw_noise": math.inf}, {"action_latency": 1.5},
                                 {"action_latency": -1}, {"vesc_deadband": "yes"}])
def test_bad_randomization_kwargs_raise_config_error(bad: dict) -> None:
    with pytest.raises(ConfigError):
        gym.make("ReloPush-m3-v0", **bad)


def test_preset_fields_can_be_overridden_and_json_lists_are_accepted() -> None:
    cfg = EnvConfig.from_kwargs({"randomization": "real_robot", "action_latency": 0,
                                 "box_mass_range": [0.3, 0.6]})
    r = cfg.randomization_settings
    assert r.action_latency == 0 and r.box_mass == (0.3, 0.6)
    assert r.vesc_deadband and r.floor_friction == PRESETS["real_robot"].floor_friction
    assert cfg.box_mass_range == (0.3, 0.6)
    hash(cfg)
