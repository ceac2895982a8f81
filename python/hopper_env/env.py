"""The Gymnasium environment: one step is one hop of the pneumatic monopod."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any, Protocol, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from . import _core
from ._core import Env as CoreEnv
from .render import render_frame
from .scenarios import ScenarioLike, scenario_json

OBS_LOW = np.array(_core.OBS_LOW, dtype=np.float32)
OBS_HIGH = np.array(_core.OBS_HIGH, dtype=np.float32)

#: Frames per second of a rendered episode: one frame per hop, and a hop lasts
#: about half a second of simulated time.
RENDER_FPS = 2
DEFAULT_RENDER_SIZE = (480, 640)

#: The environment versions (``hopper_env/PneumaticHopper-v0``, ``-v1``).
ENV_VERSIONS: tuple[int, ...] = (0, 1)
#: v1: the setting (m) that normalized action 0 means, and metres per unit action
#: below and above 0 (docs/environment.md, Action).
NORMALIZED_CENTRE_V1: float = _core.NORMALIZED_CENTRE_V1
NORMALIZED_SCALE_BELOW_V1: float = _core.NORMALIZED_SCALE_BELOW_V1
NORMALIZED_SCALE_ABOVE_V1: float = _core.NORMALIZED_SCALE_ABOVE_V1
#: The residual mode's defaults: base policy, metres per unit action.
DEFAULT_RESIDUAL_BASE: str = _core.DEFAULT_RESIDUAL_BASE
DEFAULT_RESIDUAL_SCALE: float = _core.DEFAULT_RESIDUAL_SCALE
#: v1's default cost of a hop lost to a failure, m (v0: 0).
DEFAULT_LOST_HOP_COST_V1: float = _core.DEFAULT_LOST_HOP_COST_V1


def action_to_float(action: Any) -> float:
    """A scalar action from a float, an int, or an array of shape () or (1,).

    Raises ``ValueError`` for a wrong shape and ``TypeError`` for a non-numeric type;
    non-finite values are rejected by the core (``HopperEnvError``, a ``ValueError``).
    """
    if type(action) is np.ndarray:
        # The common case, a float array of shape (1,) from the action space, in a few
        # attribute reads: this parsing was most of a step's Python cost
        # (results/perf/perf.md).
        if action.shape == (1,) and action.dtype.kind == "f":
            return float(action[0])
        arr = action
    elif isinstance(action, (float, int, np.floating, np.integer)) and not isinstance(action, (bool, np.bool_)):
        try:
            return float(action)
        except OverflowError:
            raise ValueError(
                f"action must be a finite number with magnitude below 1.8e308, got an int "
                f"of {int(action).bit_length()} bits"
            ) from None
    elif isinstance(action, (list, tuple)):
        arr = np.asarray(action)
    elif isinstance(action, np.ndarray):
        arr = np.asarray(action)
    else:
        raise TypeError(f"action must be a float or an array of shape (1,), got {type(action).__name__}")
    if arr.dtype.kind not in "fiu":
        raise TypeError(f"action must be numeric, got an array of dtype {arr.dtype}")
    if arr.shape not in ((1,), ()):
        raise ValueError(f"action must have shape (1,), got shape {arr.shape}")
    return float(arr.reshape(-1)[0])


def check_render_size(render_size: Any) -> tuple[int, int]:
    """(height, width) in pixels, each in [16, 8192]."""
    try:
        size = tuple(render_size)
    except TypeError:
        size = ()
    if len(size) != 2 or not all(
        isinstance(v, (int, np.integer)) and not isinstance(v, bool) and 16 <= v <= 8192 for v in size
    ):
        raise ValueError(f"render_size must be (height, width) in pixels within [16, 8192], got {render_size!r}")
    return int(size[0]), int(size[1])


def check_modes(render_mode: Any, action_mode: Any, render_modes: Sequence[str]) -> None:
    """`render_mode` None or one of `render_modes`; `action_mode` a str (its value is
    checked by the core)."""
    if render_mode is not None and render_mode not in render_modes:
        raise ValueError(f"render_mode must be None or one of {list(render_modes)}, got {render_mode!r}")
    if not isinstance(action_mode, str):
        raise TypeError(f"action_mode must be a str, got {type(action_mode).__name__}")


def check_version_args(env_version: Any, residual_base: Any) -> int:
    """`env_version` one of `ENV_VERSIONS`, `residual_base` a str (its name and the
    numbers are checked by the core)."""
    if isinstance(env_version, bool) or not isinstance(env_version, (int, np.integer)):
        raise TypeError(f"env_version must be an int, one of {list(ENV_VERSIONS)}, got {type(env_version).__name__}")
    if int(env_version) not in ENV_VERSIONS:
        raise ValueError(f"env_version must be one of {list(ENV_VERSIONS)}, got {env_version}")
    if not isinstance(residual_base, str):
        raise TypeError(f"residual_base must be a baseline name (a str), got {type(residual_base).__name__}")
    return int(env_version)


def rust_seed(generator: np.random.Generator) -> int:
    """The seed of the Rust RNG (ChaCha8), drawn from the environment's np_random."""
    return int(generator.integers(2**63))


class _OptionsCore(Protocol):
    @property
    def env_version(self) -> int: ...
    @property
    def action_mode(self) -> str: ...
    @property
    def lost_hop_cost(self) -> float: ...
    @property
    def residual_base(self) -> str | None: ...
    @property
    def residual_scale(self) -> float: ...


class CoreOptions:
    """The environment options both the single and the vector environment expose, read
    from their Rust core (docs/environment.md, Arguments)."""

    _core: _OptionsCore

    @property
    def env_version(self) -> int:
        """0 or 1: the version of `hopper_env/PneumaticHopper-v0` / `-v1`."""
        return self._core.env_version

    @property
    def action_mode(self) -> str:
        """`"metres"`, `"normalized"` or `"residual"`."""
        return self._core.action_mode

    @property
    def lost_hop_cost(self) -> float:
        """Cost of each hop lost to a failure and cap of a hop's tracking cost, m."""
        return self._core.lost_hop_cost

    @property
    def residual_base(self) -> str | None:
        """The residual mode's base policy (None in the other modes)."""
        return self._core.residual_base

    @property
    def residual_scale(self) -> float:
        """Metres per unit of a residual action."""
        return self._core.residual_scale


class JsonPickled:
    """Pickling through the Rust core's JSON (state, RNG, counters, bit exact): the
    instance's attributes with ``_core`` as its ``to_json()``, rebuilt by the class's
    `_core_from_json` (its core class's ``from_json``)."""

    _core: Any

    @staticmethod
    def _core_from_json(text: str) -> Any:
        raise NotImplementedError

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_core"] = self._core.to_json()
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        core_json = state.pop("_core")
        self.__dict__.update(state)
        self._core = self._core_from_json(core_json)


class _SingleCore(_OptionsCore, Protocol):
    def reset(self, seed: int | None = None) -> NDArray[np.float64]: ...
    def step(self, action: float) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]: ...
    def observation(self) -> NDArray[np.float64]: ...
    def observation32(self) -> NDArray[np.float32]: ...
    def true_observation(self) -> NDArray[np.float64]: ...
    @property
    def max_hops(self) -> int: ...
    @property
    def base_action(self) -> float: ...
    def scenario_json(self) -> str: ...
    def config_json(self) -> str: ...
    def get_state(self) -> str: ...
    def set_state(self, state_json: str) -> None: ...


class SingleEnvMethods(CoreOptions):
    """What the planar and the 3-D single environments share over their Rust core: the
    Gymnasium reset and step, and the methods beyond the API."""

    _core: _SingleCore
    _rust_seeded: bool
    _last_info: dict[str, Any]
    np_random: np.random.Generator

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Starts an episode at the first apex. `options` is accepted and unused."""
        if isinstance(seed, bool):
            # gymnasium takes True as seed 1; a bool is never a seed (as the vector env).
            raise TypeError("seed must be an int or None, got bool")
        super().reset(seed=seed)  # type: ignore[misc]
        if seed is not None or not self._rust_seeded:
            self._core.reset(rust_seed(self.np_random))
            self._rust_seeded = True
        else:
            self._core.reset(None)
        self._last_info = {}
        return self._core.observation32(), {}

    def step(self, action: Any) -> tuple[NDArray[np.float32], SupportsFloat, bool, bool, dict[str, Any]]:
        _, reward, terminated, truncated, info = self._core.step(action_to_float(action))
        self._last_info = info
        return self._core.observation32(), reward, terminated, truncated, info

    def observation64(self) -> NDArray[np.float64]:
        """The current observation, float64 and unclipped (with sensor noise if any)."""
        return self._core.observation()

    def true_observation(self) -> NDArray[np.float64]:
        """The noise-free observation at the current apex, float64."""
        return self._core.true_observation()

    @property
    def max_hops(self) -> int:
        """Hops of an episode (the truncation limit)."""
        return self._core.max_hops

    @property
    def base_action(self) -> float:
        """The base policy's setting at the current apex, m (0 outside the residual
        mode or a running episode)."""
        return self._core.base_action

    @property
    def scenario(self) -> dict[str, Any]:
        """The scenario in effect (with the overrides merged), as a dict."""
        out: dict[str, Any] = json.loads(self._core.scenario_json())
        return out

    @property
    def config(self) -> dict[str, Any]:
        """The simulator configuration (plant, control, integrator), as a dict."""
        out: dict[str, Any] = json.loads(self._core.config_json())
        return out

    def get_state(self) -> str:
        """A JSON snapshot of the whole simulation (state, RNG, targets, counters)."""
        return self._core.get_state()

    def set_state(self, state: str) -> None:
        """Continues from a `get_state()` snapshot of an environment of the same
        scenario; the next `step` is bit-identical to the one after the snapshot. A
        snapshot whose targets are not the ones the scenario and its seed give is
        refused with a ValueError naming the field (docs/environment.md, Snapshots)."""
        if not isinstance(state, str):
            raise TypeError(f"state must be the str from get_state(), got {type(state).__name__}")
        self._core.set_state(state)
        self._rust_seeded = True
        self._last_info = {}


class PneumaticHopperEnv(SingleEnvMethods, gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Hopping-height control of a planar pneumatic one-legged hopper.

    ## Description

    The planar monopod of Harbick & Sukhatme, "Controlling Hopping Height of a
    Pneumatic Monopod" (ICRA 2002): a rigid body on a massless prismatic leg with an
    air spring and a point foot, running Raibert's three-part controller. Forward speed
    (foot placement in flight) and body attitude (hip torque in stance) are handled by
    the built-in low-level loops; the agent is the *height* controller. At every apex
    it chooses the leg-length setting L_set that the leg servo holds from this apex to
    the coming touch-down, and the hybrid dynamics (descent, touch-down, stance with the
    air spring, lift-off at the leg stop, ascent) are integrated exactly, with every
    transition located as an event, up to the next apex. One `step` is one hop.

    ## Action Space

    `Box(0.15, 0.285, (1,), float32)`: the leg-length setting L_set in metres (the
    default `action_mode="metres"`); the bounds come from the scenario (`action_low`,
    `action_high`). The other modes take `Box(-1, 1, (1,), float32)`:

    - `action_mode="normalized"`: in v1, L_set = 0.282 + 0.09 a m for a < 0 and
      0.282 + 0.003 a m for a >= 0 (`NORMALIZED_CENTRE_V1`, `NORMALIZED_SCALE_BELOW_V1`,
      `NORMALIZED_SCALE_ABOVE_V1`): a = 0 is a setting that survives every shipped
      scenario, and [-1, 1] covers [0.192, 0.285] m, every setting `exact_td_1d` uses;
      in v0, mapped onto the whole box, L_set = low + (a + 1) / 2 (high - low).
    - `action_mode="residual"`: L_set = base(obs) + `residual_scale` a, a correction to
      the setting of the base policy `residual_base` (default `"exact_td_1d"`, 0.01 m
      per unit), which sees the same observation as the agent; a = 0 flies the base
      policy's episode. `info["base_action"]` is the base's setting.

    Out-of-range actions are clipped, and so is the setting, to the scenario's bounds
    (`info["action_clipped"]` says so; `info["setting"]` is the result); NaN, inf and
    wrong shapes raise `ValueError`.

    ## Observation Space

    `Box(low, high, (16,), float32)`, observed at the apex; the "previous hop" entries
    (superscript k) describe the hop that just ended, and after `reset` a virtual
    vertical lift-off that reaches the drop height. Values are clipped to the bounds.

    | Index | Name            | Meaning                                              | Unit  |
    |-------|-----------------|------------------------------------------------------|-------|
    | 0     | `y_max`         | apex height of the body c.m., y_max^k                | m     |
    | 1     | `xdot`          | forward speed at the apex                            | m/s   |
    | 2     | `phi`           | body pitch at the apex (counter-clockwise positive)  | rad   |
    | 3     | `phidot`        | body pitch rate at the apex                          | rad/s |
    | 4     | `y_d_next`      | target apex height of the coming hop, y_d^{k+1}      | m     |
    | 5     | `xdot_d_next`   | target forward speed of the coming hop               | m/s   |
    | 6     | `l_td`          | previous touch-down leg length L_td^k                | m     |
    | 7     | `theta_td`      | previous touch-down leg angle theta_td^k             | rad   |
    | 8     | `theta_lo`      | previous lift-off leg angle theta_lo^k               | rad   |
    | 9     | `ydot_lo_minus` | previous lift-off vertical speed ydot_lo-^k          | m/s   |
    | 10    | `xdot_lo_minus` | previous lift-off forward speed xdot_lo-^k           | m/s   |
    | 11    | `t_stance`      | previous stance duration T_s^k                       | s     |
    | 12    | `y_td`          | previous touch-down body height y_td^k               | m     |
    | 13    | `ydot_td`       | previous touch-down vertical speed ydot_td^k         | m/s   |
    | 14    | `y_lo`          | previous lift-off body height y_lo^k                 | m     |
    | 15    | `theta`         | leg angle at the apex                                | rad   |

    Leg angles are measured from the ground (+x axis): pi/2 is vertical. The bounds
    are `hopper_env.OBS_LOW` / `OBS_HIGH`; the names are `hopper_env.OBS_NAMES`. The
    unclipped float64 observation is `env.unwrapped.observation64()` and the noise-free
    one `env.unwrapped.true_observation()`.

    ## Rewards

    A hop that survives: minus the distance between the apex height it reached and its
    target, in metres, capped at `lost_hop_cost`: `-min(|y_max^{k+1} - y_d^{k+1}|, c)`.
    Hop k (from 0) of N that fails (fall, slip, leg bottom-out, integrator failure):
    `-(fall_penalty + c (N - k))`, the scenario's `fall_penalty` (default 1.0) plus c
    for the failing hop and each hop not flown. With c > 0 (v1: c = 0.1 m), for every
    discount gamma in (0, 1], failing at hop k returns at least
    `fall_penalty` gamma^k less than any continuation that survives from k to the
    end, and putting a failure off never lowers the return. c = 0 (v0) is the first
    version's reward: the error uncapped and a flat `-fall_penalty`, so that falling
    early can pay. The terms are in the info (`reward_tracking`, `reward_fall`,
    `reward_lost_hops`).

    ## Starting State

    The drop of the scenario: the body at rest (vertically) at `initial.y0` (plus a
    uniform jitter of `initial.y0_jitter`), level, with forward speed `initial.xdot0`,
    the leg vertical at L_max = 0.285 m. `reset` returns the observation at this first
    apex. Scenarios with `random_targets` draw new target heights at every reset.

    ## Episode End

    - Termination: the hop failed (`info["failure"]` is `"fall"`, `"slip"`,
      `"bottom_out"`, `"non_finite"` or `"integrator"`, with `info["failure_detail"]`).
    - Truncation: the scenario's hop count is reached (`vertical`: 100 hops,
      `vertical_short`: 20, `lateral_050` / `lateral_045`: 150). The environment
      truncates itself; it is registered without a `TimeLimit` wrapper.

    ## Arguments

    ```python
    import gymnasium as gym
    import hopper_env  # registers the environment

    env = gym.make(
        "hopper_env/PneumaticHopper-v1",   # or -v0
        scenario="vertical",          # built-in name, path to a JSON file, or a dict
        overrides={"plant": {"n_poly": 1.4}},  # merged into the scenario's overrides
        action_mode="metres",         # or "normalized", "residual"
        render_mode=None,             # or "rgb_array"
        lost_hop_cost=None,           # None: the version's default (v1 0.1 m, v0 0)
        residual_base="exact_td_1d",  # residual mode: the base policy
        residual_scale=0.01,          # residual mode: metres per unit action
    )
    ```

    A process that has not imported `hopper_env` (a subprocess worker of
    `AsyncVectorEnv`, a spawned scorer) does not know the ids: import it there, or
    give the module with the id, `gym.make("hopper_env:hopper_env/PneumaticHopper-v1")`.

    - `scenario`: a name of `hopper_env.builtin_scenarios()` (each described in
      docs/environment.md, Scenarios), a path to a scenario JSON file, or a dict in the
      same format.
    - `overrides`: `{"plant": {...}, "control": {...}, "integrator": {...}}`,
      merged parameter by parameter into the scenario's `overrides`. Unknown sections
      or parameters and out-of-range values raise `ValueError` naming them.
    - `action_mode`: `"metres"` (default), `"normalized"` or `"residual"`.
    - `env_version`: 0 or 1 (default 0); the registered ids set it, `-v1` gives 1.
    - `lost_hop_cost`: m per hop lost to a failure, also the cap of a hop's tracking
      cost, finite in [0, 1000]; None gives the version's default (v0: 0, v1: 0.1).
    - `residual_base`: the residual mode's base policy, any name of
      `hopper_env.baselines.NAMES` (not the oracles, which need the simulator); checked
      in every mode.
    - `residual_scale`: metres per unit of residual action, in (0, 1] (default 0.01).
    - `render_mode`: `None` or `"rgb_array"` (a `(480, 640, 3)` uint8 frame at the
      current apex with the path of the last hop and the target height).
    - `render_size`: `(height, width)` of the frame in pixels.

    ## Info

    Every step returns these keys, in this order (`hopper_env.INFO_KEYS`, units
    `INFO_UNITS`, flags `INFO_BOOL_KEYS`, counts `INFO_INT_KEYS`); a float is NaN where its phase did not
    happen (a hop that failed before touch-down has no touch-down entries).

    | Key                     | Type        | Unit   | Meaning                                                                   |
    |-------------------------|-------------|--------|---------------------------------------------------------------------------|
    | `hop`                   | int         | 1      | index k of the hop, from 0                                                |
    | `time`                  | float       | s      | simulated time at the end of the hop                                      |
    | `apex_height`           | float       | m      | apex height the hop reached, y_max^{k+1} (NaN after a failure)            |
    | `target_height`         | float       | m      | target apex height of the hop, y_d^{k+1}                                  |
    | `error`                 | float       | m      | apex_height - target_height                                               |
    | `speed`                 | float       | m/s    | forward speed at the apex (at the failure after one)                      |
    | `target_speed`          | float       | m/s    | target forward speed of the hop                                           |
    | `action_raw`            | float       | m or 1 | the action as given (metres, or [-1, 1] normalized or residual)           |
    | `action_applied`        | float       | m      | leg setting L_set applied, after clipping and actuator noise              |
    | `action_clipped`        | bool        | -      | the action, or the setting it maps to, was outside its bounds and clipped |
    | `setting`               | float       | m      | leg setting the action maps to, within the action bounds, before actuator noise |
    | `base_action`           | float       | m      | setting of the base policy in the residual mode (0 in the other modes)    |
    | `y_td`                  | float       | m      | body height at touch-down, y_td                                           |
    | `ydot_td`               | float       | m/s    | vertical speed at touch-down, ydot_td                                     |
    | `xdot_td`               | float       | m/s    | forward speed at touch-down                                               |
    | `l_td`                  | float       | m      | leg length at touch-down, L_td                                            |
    | `theta_td`              | float       | rad    | leg angle at touch-down, theta_td                                         |
    | `y_lo`                  | float       | m      | body height at lift-off, y_lo                                             |
    | `ydot_lo_minus`         | float       | m/s    | vertical speed just before the stop impact at lift-off, ydot_lo-          |
    | `ydot_lo_plus`          | float       | m/s    | vertical speed just after the stop impact at lift-off, ydot_lo+           |
    | `xdot_lo_minus`         | float       | m/s    | forward speed just before the stop impact at lift-off, xdot_lo-           |
    | `theta_lo`              | float       | rad    | leg angle at lift-off, theta_lo                                           |
    | `t_descent`             | float       | s      | duration of the descent (apex to touch-down)                              |
    | `t_stance`              | float       | s      | duration of the stance, T_s                                               |
    | `t_ascent`              | float       | s      | duration of the ascent (lift-off to apex)                                 |
    | `touchdown_energy_loss` | float       | J      | foot kinetic energy lost at touch-down                                    |
    | `unloaded`              | bool        | -      | the stance ended by unloading (the foot left without a stop impact)       |
    | `integrator_steps`      | int         | 1      | integrator steps of the hop, accepted and rejected                        |
    | `reward_tracking`       | float       | m      | tracking part of the reward, minus the absolute error, capped at lost_hop_cost when positive (0 after a failure) |
    | `reward_fall`           | float       | 1      | failure part of the reward, -fall_penalty (0 without a failure)           |
    | `reward_lost_hops`      | float       | m      | -lost_hop_cost for the failing hop and each hop not flown (0 without a failure) |
    | `failure`               | str or None | -      | why the hop ended the episode (one of the failure reasons), or none       |
    | `failure_detail`        | str or None | -      | what the failure was, in words, or none                                   |

    ## Seeding and Snapshots

    `reset(seed=s)` seeds `np_random` and seeds the Rust RNG (ChaCha8, sensor
    and actuator noise, random targets, drop jitter) with an integer drawn from it;
    `reset()` without a seed continues the Rust RNG stream. Runs are reproducible bit
    for bit. `get_state()` / `set_state()` snapshot and restore the whole simulation
    (for search and MPC); pickling goes through the same serialisation (with the
    version, action mode, reward settings and the base policy's name).

    ## Version History

    - v1: a failure never scores better than surviving: hop errors capped at
      `lost_hop_cost` (default 0.1 m) and a failure charged `lost_hop_cost` for itself
      and each hop not flown, on top of `fall_penalty`; normalized action 0 is the
      survivable 0.282 m, with 0.09 m per unit below and 0.003 m above (v0: 0.2175 m,
      which bottoms out);
      the residual action mode (also available in v0); info `setting`, `base_action`,
      `reward_lost_hops`.
    - v0: initial version (flat fall penalty, normalized actions spanning the box).
    """

    _core: CoreEnv

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}

    def __init__(
        self,
        scenario: ScenarioLike = "vertical",
        overrides: Mapping[str, Any] | None = None,
        action_mode: str = "metres",
        render_mode: str | None = None,
        render_size: tuple[int, int] = DEFAULT_RENDER_SIZE,
        env_version: int = 0,
        lost_hop_cost: float | None = None,
        residual_base: str = DEFAULT_RESIDUAL_BASE,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
    ) -> None:
        check_modes(render_mode, action_mode, self.metadata["render_modes"])
        version = check_version_args(env_version, residual_base)
        self.render_mode = render_mode
        self.render_size = check_render_size(render_size)
        self._scenario_json = scenario_json(scenario, overrides)
        self._core = _core.Env(
            self._scenario_json,
            action_mode,
            record_path=render_mode is not None,
            env_version=version,
            lost_hop_cost=lost_hop_cost,
            residual_base=residual_base,
            residual_scale=residual_scale,
        )
        self._rust_seeded = False
        lo, hi = self._core.action_bounds()
        self.action_space = spaces.Box(low=np.float32(lo), high=np.float32(hi), shape=(1,), dtype=np.float32)
        self.observation_space = spaces.Box(low=OBS_LOW, high=OBS_HIGH, dtype=np.float32)
        self._setup_view()
        self._last_info: dict[str, Any] = {}

    def _setup_view(self) -> None:
        cfg = json.loads(self._core.config_json())
        self._l_max = float(cfg["plant"]["l_max"])
        self._d_hip = float(cfg["plant"]["d_hip"])
        sc = json.loads(self._core.scenario_json())
        heights = [float(sc["initial"]["y0"]) + float(sc["initial"].get("y0_jitter", 0.0))]
        heights += [float(h) for h in self._core.targets()[:, 0]]
        if sc.get("random_targets"):
            heights.append(float(sc["random_targets"]["y_max"]))
        self._y_top = max(max(heights), self._l_max + self._d_hip + 0.1) + 0.2

    # ---- the Gymnasium API -------------------------------------------------------

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                'You can specify the render_mode at initialization, e.g. render_mode="rgb_array"'
            )
            return None
        core = self._core
        obs = core.true_observation()
        info = self._last_info
        return render_frame(
            state=core.sim_state(),
            path=core.last_path(),
            target_height=float(obs[4]),
            l_max=self._l_max,
            d_hip=self._d_hip,
            y_top=self._y_top,
            size=self.render_size,
            hop=core.hop_index,
            max_hops=core.max_hops,
            apex_height=float(obs[0]) if core.status != "terminated" else None,
            failure=info.get("failure"),
        )

    # ---- beyond the Gymnasium API ------------------------------------------------

    @property
    def targets(self) -> NDArray[np.float64]:
        """Targets (apex height m, speed m/s) of every hop of the episode, (hops, 2)
        (scenarios with random targets draw new ones at each reset)."""
        return self._core.targets()

    @property
    def core(self) -> CoreEnv:
        """The Rust environment."""
        return self._core

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_core"] = self._core.to_json()
        state["_record_path"] = self._core.record_path
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        core_json = state.pop("_core")
        record = state.pop("_record_path", False)
        self.__dict__.update(state)
        self._core = _core.Env.from_json(core_json, record_path=record)
