"""Pneumatic one-legged hopper benchmark: a Gymnasium environment for hopping-height
control (Harbick & Sukhatme, ICRA 2002), simulated exactly in Rust.

Importing the package registers ``hopper_env/PneumaticHopper-v0``::

    import gymnasium as gym
    import hopper_env

    env = gym.make("hopper_env/PneumaticHopper-v0", scenario="vertical")
    envs = gym.make_vec("hopper_env/PneumaticHopper-v0", num_envs=64,
                        vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

from ._core import (
    FAILURE_REASONS,
    INFO_BOOL_KEYS,
    INFO_INT_KEYS,
    INFO_KEYS,
    INFO_UNITS,
    OBS_DIM,
    OBS_HIGH,
    OBS_LOW,
    OBS_NAMES,
    OBS_UNITS,
    PATH_COLUMNS,
    PHASE_NAMES,
    PLANT_VERSION,
    STATE_DIM,
    STATE_NAMES,
    HopperEnvError,
    __version__,
)
from .env import PneumaticHopperEnv
from .registration import ENV_ID, register_envs
from .render import render_frame
from .scenarios import builtin_scenarios, load_scenario, scenario_json
from .vector import VectorPneumaticHopperEnv

__all__ = [
    "ENV_ID",
    "FAILURE_REASONS",
    "INFO_BOOL_KEYS",
    "INFO_INT_KEYS",
    "INFO_KEYS",
    "INFO_UNITS",
    "OBS_DIM",
    "OBS_HIGH",
    "OBS_LOW",
    "OBS_NAMES",
    "OBS_UNITS",
    "PATH_COLUMNS",
    "PHASE_NAMES",
    "PLANT_VERSION",
    "STATE_DIM",
    "STATE_NAMES",
    "HopperEnvError",
    "PneumaticHopperEnv",
    "VectorPneumaticHopperEnv",
    "__version__",
    "builtin_scenarios",
    "load_scenario",
    "render_frame",
    "scenario_json",
]

register_envs()
