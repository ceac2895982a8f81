"""The one place where the environment is registered with Gymnasium."""

from __future__ import annotations

import gymnasium as gym

#: The first version: flat fall penalty, normalized actions spanning the action box.
ENV_ID_V0 = "hopper_env/PneumaticHopper-v0"
#: Failures charged the hops lost, normalized actions centred on a useful setting
#: (docs/environment.md, Versions).
ENV_ID_V1 = "hopper_env/PneumaticHopper-v1"
#: The default id stays v0, so that code and results written against it keep their
#: meaning; new training code should use ENV_ID_V1.
ENV_ID = ENV_ID_V0
#: The 3-D plant (issue 26; docs/environment3d.md): the planar v1's actions and reward.
ENV_ID_3D_V1 = "hopper_env/PneumaticHopper3D-v1"
#: Every registered planar id with the ``env_version`` it passes.
ENV_IDS: dict[str, int] = {ENV_ID_V0: 0, ENV_ID_V1: 1}


def register_envs() -> None:
    """Registers ``hopper_env/PneumaticHopper-v0``, ``-v1`` and
    ``hopper_env/PneumaticHopper3D-v1`` (once; called on import).

    - No ``max_episode_steps``: the environment truncates itself at the scenario's hop
      count, which a fixed TimeLimit could not know.
    - ``order_enforce=False``: the environment itself raises a ``ValueError``
      (``HopperEnvError``) for ``step()`` before ``reset()``.
    - ``vector_entry_point``: ``gym.make_vec(..., vectorization_mode="vector_entry_point")``
      builds the native :class:`hopper_env.VectorPneumaticHopperEnv` (the 3-D id:
      :class:`hopper_env.VectorPneumaticHopper3DEnv`).
    - ``kwargs={"env_version": v}``: the id chooses the version, for single and vector
      environments alike.

    A process that has not imported ``hopper_env`` (a subprocess worker of
    ``AsyncVectorEnv``, a spawned scorer) knows neither id; ``gym.make`` imports the
    package itself when given ``"hopper_env:hopper_env/PneumaticHopper-v1"``.
    """
    for env_id, version in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="hopper_env.env:PneumaticHopperEnv",
            vector_entry_point="hopper_env.vector:VectorPneumaticHopperEnv",
            max_episode_steps=None,
            order_enforce=False,
            nondeterministic=False,
            kwargs={"env_version": version},
        )
    if ENV_ID_3D_V1 not in gym.registry:
        gym.register(
            id=ENV_ID_3D_V1,
            entry_point="hopper_env.env3d:PneumaticHopper3DEnv",
            vector_entry_point="hopper_env.vector3d:VectorPneumaticHopper3DEnv",
            max_episode_steps=None,
            order_enforce=False,
            nondeterministic=False,
        )
