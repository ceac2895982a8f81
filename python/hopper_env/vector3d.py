"""The native vector environment on the 3-D plant: N hoppers stepped together in Rust."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from . import _core
from ._core import VecEnv3d as CoreVecEnv3d
from .env import (
    DEFAULT_RENDER_SIZE,
    DEFAULT_RESIDUAL_BASE,
    DEFAULT_RESIDUAL_SCALE,
    RENDER_FPS,
    check_modes,
    check_render_size,
    check_version_args,
)
from .env3d import OBS3D_HIGH, OBS3D_LOW
from .render3d import frame_at_apex
from .scenarios import ScenarioLike, scenario_json
from .vector import _NEXT_STEP, VectorEnvMethods


class VectorPneumaticHopper3DEnv(VectorEnvMethods, gym.vector.VectorEnv):
    """`num_envs` copies of :class:`hopper_env.PneumaticHopper3DEnv` stepped in Rust.

    `step` releases the GIL and steps all sub-environments on `num_threads` threads
    (default: one per core), as :class:`hopper_env.VectorPneumaticHopperEnv` does (the
    same Rust code). Autoreset is gymnasium's next-step mode: a sub-environment whose
    episode ended in the previous step is reset in this one (its action is ignored; its
    RNG stream continues) and returns its reset observation with reward 0 and both flags
    False.

    Returns numpy arrays only: observations `(num_envs, 23)` float32, rewards float64,
    `terminated` and `truncated` bool, and `info` as a dict of arrays with
    gymnasium's `_key` masks (False for sub-environments reset in that step, whose
    values are 0): the keys of :class:`hopper_env.VectorPneumaticHopperEnv`'s info,
    then `lateral_speed` and `push` (float64, as the single 3-D environment's).

    Seeding follows `SyncVectorEnv`: `reset(seed=s)` seeds sub-environment i with
    `s + i`, a list gives one seed each; sub-environment i then behaves bit for bit
    like `PneumaticHopper3DEnv` reset with the same seed and given the same actions,
    whatever `num_threads`.

    Arguments: `num_envs`, and `scenario`, `overrides`, `action_mode`, `render_mode`,
    `render_size`, `env_version` (must be 1), `lost_hop_cost`, `residual_base`,
    `residual_scale` as for the single 3-D environment; `num_threads` (None: one per
    core). `render()` returns one frame per sub-environment (side and top view, as
    the single environment's). Pickling keeps every sub-environment's state, RNG and
    pending autoreset.
    """

    _core: CoreVecEnv3d

    metadata: dict[str, Any] = {
        "render_modes": ["rgb_array"],
        "render_fps": RENDER_FPS,
        "autoreset_mode": _NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        scenario: ScenarioLike = "vertical_3d",
        overrides: Mapping[str, Any] | None = None,
        action_mode: str = "metres",
        render_mode: str | None = None,
        render_size: tuple[int, int] = DEFAULT_RENDER_SIZE,
        num_threads: int | None = None,
        env_version: int = 1,
        lost_hop_cost: float | None = None,
        residual_base: str = DEFAULT_RESIDUAL_BASE,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
    ) -> None:
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool):
            raise TypeError(f"num_envs must be an int, got {type(num_envs).__name__}")
        if num_threads is not None and (not isinstance(num_threads, (int, np.integer)) or num_threads < 1):
            raise ValueError(f"num_threads must be None or a positive int, got {num_threads!r}")
        check_modes(render_mode, action_mode, self.metadata["render_modes"])
        if check_version_args(env_version, residual_base) != 1:
            raise ValueError(f"env_version must be 1 for the 3-D environment, got {env_version}")
        self.render_mode = render_mode
        self.render_size = check_render_size(render_size)
        self._core = _core.VecEnv3d(
            scenario_json(scenario, overrides),
            int(num_envs),
            action_mode,
            num_threads=int(num_threads or 0),
            lost_hop_cost=lost_hop_cost,
            residual_base=residual_base,
            residual_scale=residual_scale,
        )
        self.num_envs = int(num_envs)
        lo, hi = self._core.action_bounds()
        self.single_action_space = spaces.Box(low=np.float32(lo), high=np.float32(hi), shape=(1,), dtype=np.float32)
        self.single_observation_space = spaces.Box(low=OBS3D_LOW, high=OBS3D_HIGH, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._seeded = np.zeros(self.num_envs, dtype=bool)
        self._d_hip = float(json.loads(self._core.config_json())["plant"]["d_hip"])
        self._last_failure: list[str | None] = [None] * self.num_envs

    def render(self) -> tuple[NDArray[np.uint8], ...] | None:
        """One frame per sub-environment (as `SyncVectorEnv.render`)."""
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                'You can specify the render_mode at initialization, e.g. render_mode="rgb_array"'
            )
            return None
        core = self._core
        return tuple(
            frame_at_apex(
                state=core.sim_state(i),
                true_obs=core.true_observation(i),
                targets=core.targets(i),
                hop=core.hop_index(i),
                max_hops=core.max_hops,
                d_hip=self._d_hip,
                size=self.render_size,
                failure=self._last_failure[i],
            )
            for i in range(self.num_envs)
        )

    @property
    def core(self) -> CoreVecEnv3d:
        """The Rust vector environment."""
        return self._core

    @staticmethod
    def _core_from_json(text: str) -> CoreVecEnv3d:
        return _core.VecEnv3d.from_json(text)
