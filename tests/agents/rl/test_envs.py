"""The env factory: Monitor success, seeding, Dummy == Subproc, normalisation round trip."""

from __future__ import annotations

import numpy as np
import pytest

from agents.rl.envs import load_normalization, make_vec_env

KW = {"n_boxes": 1, "max_episode_steps": 5}


def test_dummy_and_subproc_envs_see_the_same_episodes() -> None:
    dummy = make_vec_env("ReloPush-Random-v0", 2, 3, KW, "dummy")
    sub = make_vec_env("ReloPush-Random-v0", 2, 3, KW, "subproc")
    try:
        a, b = dummy.reset(), sub.reset()
        assert np.array_equal(a, b) and not np.array_equal(a[0], a[1])  # env i: seed 3 + i
        act = np.full((2, 2), 0.5, dtype=np.float32)
        ends = []
        for _ in range(6):  # through an episode end (5 steps) and the automatic reset
            oa, ra, da, ia = dummy.step(act)
            ob, rb, db, ib = sub.step(act)
            # Dummy buffers rewards as float32, Subproc stacks the env's float64 rewards
            assert np.array_equal(oa, ob) and np.array_equal(ra, rb.astype(np.float32))
            assert np.array_equal(da, db)
            ends += [i for i in ia if "episode" in i]
        assert ends and all(isinstance(i["is_success"], bool | np.bool_) for i in ends)
    finally:
        dummy.close()
        sub.close()


def test_normalisation_statistics_round_trip(tmp_path) -> None:
    venv = make_vec_env("ReloPush-Random-v0", 1, 0, KW, normalize={"norm_reward": False})
    venv.reset()
    for _ in range(20):
        venv.step(np.array([[0.3, 0.1]], dtype=np.float32))
    venv.save(str(tmp_path / "norm.pkl"))
    frozen = load_normalization(tmp_path / "norm.pkl", make_vec_env("ReloPush-Random-v0", 1,
                                                                    0, KW), training=False)
    assert np.array_equal(frozen.obs_rms.mean, venv.obs_rms.mean) and not frozen.training
    with pytest.raises(ValueError, match="vec must be"):
        make_vec_env("ReloPush-Random-v0", 1, 0, KW, "threads")
    with pytest.raises(ValueError, match="n_envs"):
        make_vec_env("ReloPush-Random-v0", 0, 0, KW)
