"""The Gymnasium environment on the 3-D plant: one step is one hop."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from . import _core
from ._core import Env3d as CoreEnv3d
from .env import (
    DEFAULT_RENDER_SIZE,
    DEFAULT_RESIDUAL_BASE,
    DEFAULT_RESIDUAL_SCALE,
    RENDER_FPS,
    JsonPickled,
    SingleEnvMethods,
    check_modes,
    check_render_size,
    check_version_args,
)
from .render3d import frame_at_apex
from .scenarios import ScenarioLike, scenario_json

OBS3D_LOW = np.array(_core.OBS3D_LOW, dtype=np.float32)
OBS3D_HIGH = np.array(_core.OBS3D_HIGH, dtype=np.float32)


class PneumaticHopper3DEnv(SingleEnvMethods, JsonPickled, gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Hopping-height control of a 3-D pneumatic one-legged hopper.

    ## Description

    The paper's future work (Harbick & Sukhatme, ICRA 2002, Section V): the planar
    monopod of `hopper_env/PneumaticHopper-v1` as a rigid body in space
    (docs/model3d.md) with a full inertia, attitude as a unit quaternion, a point foot
    on a massless prismatic leg with a 2-axis hip, the same air spring, leg stop and
    impacts, a Coulomb friction cone, Raibert's foot placement on both horizontal axes
    of the commanded frame and the stance attitude servo on pitch and roll (yaw
    passive). The agent is the height controller, as in the planar environment: at
    every apex it chooses the leg-length setting L_set for the coming touch-down. Each
    hop has a commanded velocity (speed and heading) that the low-level loops track,
    and a scenario may push the hopper sideways at seeded apexes.

    ## Action Space

    As `hopper_env/PneumaticHopper-v1`: `Box(0.15, 0.285, (1,), float32)` metres, or
    `Box(-1, 1, (1,), float32)` in the `"normalized"` and `"residual"` modes (the v1
    maps; the residual base is a planar controller given the first 16 entries).

    ## Observation Space

    `Box(low, high, (23,), float32)` at the apex. Entries 0-15 are the planar
    environment's, read in the commanded frame of the hop just flown (forward
    e_f = (cos psi, 0, -sin psi), up, pitch axis e_f x up; docs/environment3d.md), so
    a planar controller runs on `obs[:16]` unchanged; `xdot_d_next` (5) is the coming
    hop's commanded speed. Then:

    | Index | Name        | Meaning                                                  | Unit  |
    |-------|-------------|----------------------------------------------------------|-------|
    | 16    | `zdot`      | lateral speed at the apex, along e_l                     | m/s   |
    | 17    | `roll`      | body roll at the apex, about e_f (right-handed)          | rad   |
    | 18    | `roll_rate` | body angular velocity along e_f at the apex              | rad/s |
    | 19    | `yaw`       | body yaw relative to the commanded heading, about up     | rad   |
    | 20    | `yaw_rate`  | body angular velocity about up at the apex               | rad/s |
    | 21    | `vx_d_next` | commanded velocity of the coming hop, world x            | m/s   |
    | 22    | `vz_d_next` | commanded velocity of the coming hop, world z            | m/s   |

    Names, units and bounds: `hopper_env.OBS3D_NAMES`, `OBS3D_UNITS`, `OBS3D_LOW`,
    `OBS3D_HIGH`.

    ## Rewards

    The v1 reward: `-min(|y_max^{k+1} - y_d^{k+1}|, lost_hop_cost)` for a hop that
    survives, `-(fall_penalty + lost_hop_cost (N - k))` for a failure at hop k of N.

    ## Starting State

    The scenario's drop: the body at rest at `initial.y0` (with its jitter), level,
    yawed to the first hop's heading, moving at `initial.xdot0` along it, the leg
    vertical at L_max.

    ## Episode End

    Termination on a failure (`info["failure"]`: fall, slip in any direction,
    bottom-out, integrator), truncation at the scenario's hop count.

    ## Arguments

    ```python
    env = gym.make("hopper_env/PneumaticHopper3D-v1", scenario="turn_3d",
                   action_mode="normalized", render_mode="rgb_array")
    ```

    - `scenario`: a name of `hopper_env.builtin_scenarios()` (a 3-D one, or a planar
      one, which runs as the 3-D plant's planar special case), a JSON path or a dict.
    - `overrides`: as the planar environment's, with a `"body"` section (`i_roll`,
      `i_yaw`, `c_yaw`) for a 3-D scenario.
    - `action_mode`, `lost_hop_cost`, `residual_base`, `residual_scale`: as v1.
    - `render_mode`: `None` or `"rgb_array"` (side view in the commanded frame and top
      view, side by side); `render_size`: `(height, width)`.

    ## Info

    The planar environment's keys (`hopper_env.INFO_KEYS`; `speed` and the touch-down
    and lift-off entries read in the hop's commanded frame), then `lateral_speed`
    (m/s, along e_l at the apex or the failure) and `push` (the velocity change of this
    apex's push along e_l, m/s; 0 without one).

    ## Seeding and Snapshots

    As the planar environment: `reset(seed=s)` seeds the Rust RNG (drop jitter, random
    targets, speeds and headings, pushes, noise) from `np_random`; `get_state()` /
    `set_state()` and pickling are bit exact.

    ## Version History

    - v1: initial version (the planar v1's actions and reward).
    """

    _core: CoreEnv3d

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}

    def __init__(
        self,
        scenario: ScenarioLike = "vertical_3d",
        overrides: Mapping[str, Any] | None = None,
        action_mode: str = "metres",
        render_mode: str | None = None,
        render_size: tuple[int, int] = DEFAULT_RENDER_SIZE,
        env_version: int = 1,
        lost_hop_cost: float | None = None,
        residual_base: str = DEFAULT_RESIDUAL_BASE,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
    ) -> None:
        check_modes(render_mode, action_mode, self.metadata["render_modes"])
        if check_version_args(env_version, residual_base) != 1:
            raise ValueError(f"env_version must be 1 for the 3-D environment, got {env_version}")
        self.render_mode = render_mode
        self.render_size = check_render_size(render_size)
        self._core = _core.Env3d(
            scenario_json(scenario, overrides),
            action_mode,
            lost_hop_cost=lost_hop_cost,
            residual_base=residual_base,
            residual_scale=residual_scale,
        )
        self._rust_seeded = False
        lo, hi = self._core.action_bounds()
        self.action_space = spaces.Box(low=np.float32(lo), high=np.float32(hi), shape=(1,), dtype=np.float32)
        self.observation_space = spaces.Box(low=OBS3D_LOW, high=OBS3D_HIGH, dtype=np.float32)
        self._d_hip = float(json.loads(self._core.config_json())["plant"]["d_hip"])
        self._last_info: dict[str, Any] = {}

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                'You can specify the render_mode at initialization, e.g. render_mode="rgb_array"'
            )
            return None
        core = self._core
        return frame_at_apex(
            state=core.sim_state(),
            true_obs=core.true_observation(),
            targets=core.targets(),
            hop=core.hop_index,
            max_hops=core.max_hops,
            d_hip=self._d_hip,
            size=self.render_size,
            failure=self._last_info.get("failure"),
        )

    @property
    def targets(self) -> NDArray[np.float64]:
        """Targets (apex height m, commanded speed m/s, heading rad) of every hop, (hops, 3)."""
        return self._core.targets()

    @property
    def core(self) -> CoreEnv3d:
        """The Rust environment."""
        return self._core

    @staticmethod
    def _core_from_json(text: str) -> CoreEnv3d:
        return _core.Env3d.from_json(text)
