"""The one place where the environment is registered with Gymnasium."""

from __future__ import annotations

import gymnasium as gym

ENV_ID = "hopper_env/PneumaticHopper-v0"


def register_envs() -> None:
    """Registers ``hopper_env/PneumaticHopper-v0`` (once; called on import).

    - No ``max_episode_steps``: the environment truncates itself at the scenario's hop
      count, which a fixed TimeLimit could not know.
    - ``order_enforce=False``: the environment itself raises a ``ValueError``
      (``HopperEnvError``) for ``step()`` before ``reset()``.
    - ``vector_entry_point``: ``gym.make_vec(..., vectorization_mode="vector_entry_point")``
      builds the native :class:`hopper_env.VectorPneumaticHopperEnv`.
    """
    if ENV_ID in gym.registry:
        return
    gym.register(
        id=ENV_ID,
        entry_point="hopper_env.env:PneumaticHopperEnv",
        vector_entry_point="hopper_env.vector:VectorPneumaticHopperEnv",
        max_episode_steps=None,
        order_enforce=False,
        nondeterministic=False,
    )
