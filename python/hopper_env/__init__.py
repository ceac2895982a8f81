"""Pneumatic one-legged hopper benchmark: a Gymnasium environment for hopping-height
control (Harbick & Sukhatme, ICRA 2002), simulated exactly in Rust.

Importing the package registers ``hopper_env/PneumaticHopper-v0`` and ``-v1`` (v1:
failures charged the hops lost, normalized actions centred, see the environment's
Version History), and ``hopper_env/PneumaticHopper3D-v1``, the 3-D plant::

    import gymnasium as gym
    import hopper_env

    env = gym.make("hopper_env/PneumaticHopper-v1", scenario="vertical")
    envs = gym.make_vec("hopper_env/PneumaticHopper-v1", num_envs=64,
                        vectorization_mode="vector_entry_point")

In a process that has not imported the package (a subprocess worker), name the module
in the id: ``gym.make("hopper_env:hopper_env/PneumaticHopper-v1")``.
"""

from __future__ import annotations

from ._core import (
    FAILURE_REASONS,
    INFO_BOOL_KEYS,
    INFO_INT_KEYS,
    INFO_KEYS,
    INFO_UNITS,
    OBS3D_DIM,
    OBS3D_HIGH,
    OBS3D_LOW,
    OBS3D_NAMES,
    OBS3D_UNITS,
    OBS_DIM,
    OBS_HIGH,
    OBS_LOW,
    OBS_NAMES,
    OBS_UNITS,
    PATH_COLUMNS,
    PHASE_NAMES,
    PLANT_VERSION,
    STATE3D_NAMES,
    STATE_DIM,
    STATE_NAMES,
    HopperEnvError,
    __version__,
)
from .env import PneumaticHopperEnv
from .env3d import PneumaticHopper3DEnv
from .registration import ENV_ID, ENV_ID_3D_V1, ENV_ID_V0, ENV_ID_V1, register_envs
from .render import render_frame
from .scenarios import builtin_scenarios, load_scenario, scenario_json
from .vector import VectorPneumaticHopperEnv
from .vector3d import VectorPneumaticHopper3DEnv

__all__ = [
    "ENV_ID",
    "ENV_ID_3D_V1",
    "ENV_ID_V0",
    "ENV_ID_V1",
    "FAILURE_REASONS",
    "INFO_BOOL_KEYS",
    "INFO_INT_KEYS",
    "INFO_KEYS",
    "INFO_UNITS",
    "OBS3D_DIM",
    "OBS3D_HIGH",
    "OBS3D_LOW",
    "OBS3D_NAMES",
    "OBS3D_UNITS",
    "OBS_DIM",
    "OBS_HIGH",
    "OBS_LOW",
    "OBS_NAMES",
    "OBS_UNITS",
    "PATH_COLUMNS",
    "PHASE_NAMES",
    "PLANT_VERSION",
    "STATE_DIM",
    "STATE3D_NAMES",
    "STATE_NAMES",
    "HopperEnvError",
    "PneumaticHopper3DEnv",
    "PneumaticHopperEnv",
    "VectorPneumaticHopper3DEnv",
    "VectorPneumaticHopperEnv",
    "__version__",
    "builtin_scenarios",
    "load_scenario",
    "render_frame",
    "scenario_json",
]

register_envs()
