"""What ``hopper-bench train`` does to the environment, for your own training code
(docs/harness.md, Your own training code).

The environment's observation space declares loose physical bounds (heights in
[0, 10] m, rates within ±100 rad/s) that say little about the ranges seen while
hopping (the apex height varies by a few centimetres), and its reward is minus an
error in metres (about 0.01 a hop). ``train`` therefore learns on observations
normalised by running statistics and clipped to ±`OBS_CLIP`, and on rewards times
`TRAIN_REWARD_SCALE`, with a discount of `TRAIN_GAMMA` (one step is one hop, and a
setting acts on the next apex). :func:`for_training` gives a Gymnasium environment the
same two transformations; :func:`hopper_env.sb3.training_vec_env` is the very vector
environment ``train`` builds.

The running statistics are Gymnasium's ``NormalizeObservation`` (the same parallel
update, initial count 1e-4 and epsilon 1e-8 as SB3's ``VecNormalize``, which ``train``
uses). Freeze them for evaluation (``update_running_mean = False``) and apply them in
the policy you score, or export an SB3 actor with
:func:`hopper_env.sb3.export_actor`, which stores them.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.wrappers import NormalizeObservation, TransformObservation, TransformReward
from numpy.typing import NDArray

#: ``train``'s reward factor: hop errors of about 1 cm give rewards of about 1.
TRAIN_REWARD_SCALE = 100.0
#: ``train``'s clip of the normalised observations (VecNormalize's ``clip_obs``).
OBS_CLIP = 10.0
#: ``train``'s discount: the reward of a step is decided mostly by its own action.
TRAIN_GAMMA = 0.5


def for_training(
    env: gym.Env[Any, Any], reward_scale: float = TRAIN_REWARD_SCALE, clip: float = OBS_CLIP
) -> gym.Env[Any, Any]:
    """`env` with ``train``'s observation normalisation (running mean and variance,
    then a clip to ±`clip`) and reward scale. ``get_wrapper_attr("obs_rms")`` of the
    result holds the statistics; ``set_wrapper_attr("update_running_mean", False)``
    freezes them."""
    if not (isinstance(reward_scale, (int, float)) and math.isfinite(reward_scale) and reward_scale > 0):
        raise ValueError(f"reward_scale must be a positive finite number, got {reward_scale!r}")
    if not (isinstance(clip, (int, float)) and math.isfinite(clip) and clip > 0):
        raise ValueError(f"clip must be a positive finite number, got {clip!r}")
    shape = env.observation_space.shape
    normed = NormalizeObservation(env)
    box = spaces.Box(-np.float32(clip), np.float32(clip), shape=shape, dtype=np.float32)
    clipped = TransformObservation(normed, lambda o: np.clip(o, -clip, clip).astype(np.float32), box)
    return TransformReward(clipped, lambda r: reward_scale * float(r))


def normalize(obs: Any, obs_rms: Any, clip: float = OBS_CLIP, epsilon: float = 1e-8) -> NDArray[np.float32]:
    """An observation as :func:`for_training` gives it, with frozen statistics
    `obs_rms` (its ``obs_rms``): for the policy you score."""
    mean = np.asarray(obs_rms.mean, dtype=np.float64)
    var = np.asarray(obs_rms.var, dtype=np.float64)
    x = (np.asarray(obs, dtype=np.float64) - mean) / np.sqrt(var + epsilon)
    return np.clip(x, -clip, clip).astype(np.float32)
