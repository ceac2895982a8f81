"""``hopper_env.wrappers``: your own training code sees what ``hopper-bench train``
sees (docs/harness.md, Your own training code; issue 24, item 6)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hopper_env
from hopper_env import sb3, wrappers
from hopper_env.bench import train

KW = {"action_mode": "normalized", "env_version": 1}
#: The two normalise the same statistics of the same hops; a float32 rounding of a raw
#: observation (about 6e-8) is amplified by 1 / std where an entry barely varies.
ATOL = 1e-4


def test_for_training_gives_the_training_vec_envs_observations_and_rewards() -> None:
    single = wrappers.for_training(gym.make(hopper_env.ENV_ID_V1, scenario="random_targets", action_mode="normalized"))
    vec = sb3.training_vec_env(["random_targets"], n_envs=1, seed=123, **KW)
    obs_v = vec.reset()
    obs_s, _ = single.reset(seed=123)
    np.testing.assert_allclose(obs_s, obs_v[0], rtol=0, atol=ATOL)
    rng = np.random.default_rng(0)
    for _ in range(25):
        a = rng.uniform(-0.2, 0.2, size=(1,)).astype(np.float32)  # a gait that keeps hopping
        obs_v, rew_v, done_v, _ = vec.step(a.reshape(1, 1))
        obs_s, rew_s, term, trunc, _ = single.step(a)
        assert not done_v[0] and not (term or trunc)
        np.testing.assert_allclose(obs_s, obs_v[0], rtol=0, atol=ATOL)
        assert rew_s == pytest.approx(float(rew_v[0]), rel=1e-6)
        stats_s, stats_v = single.get_wrapper_attr("obs_rms"), vec.obs_rms
        assert stats_s.count == stats_v.count
        np.testing.assert_allclose(stats_s.mean, stats_v.mean, rtol=0, atol=1e-6)
        assert abs(obs_s).max() <= wrappers.OBS_CLIP
    assert single.observation_space.contains(obs_s)


class Record(gym.ObservationWrapper[np.ndarray, np.ndarray, np.ndarray]):
    """Keeps the last raw observation."""

    def observation(self, observation: np.ndarray) -> np.ndarray:
        self.last = observation
        return observation


def test_frozen_statistics_normalize_as_the_wrapper_does() -> None:
    rec = Record(gym.make(hopper_env.ENV_ID_V1, scenario="vertical_short", action_mode="normalized"))
    env = wrappers.for_training(rec)
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros(1, dtype=np.float32))
    env.set_wrapper_attr("update_running_mean", False)
    rms = env.get_wrapper_attr("obs_rms")
    obs, *_ = env.step(np.zeros(1, dtype=np.float32))
    # The raw observation of that step, through the frozen statistics by hand.
    np.testing.assert_allclose(wrappers.normalize(rec.last, rms), obs, rtol=0, atol=1e-6)


@pytest.mark.parametrize("kw", [{"reward_scale": 0.0}, {"reward_scale": float("nan")}, {"clip": -1.0}])
def test_bad_arguments_name_the_field(kw: dict[str, float]) -> None:
    with pytest.raises(ValueError, match=next(iter(kw))):
        wrappers.for_training(gym.make(hopper_env.ENV_ID_V1, scenario="vertical_short"), **kw)


def test_train_uses_the_wrappers_constants() -> None:
    assert train.DEFAULT_REWARD_SCALE == wrappers.TRAIN_REWARD_SCALE
    assert all(h["gamma"] == wrappers.TRAIN_GAMMA for h in train.DEFAULTS.values())
