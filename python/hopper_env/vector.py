"""The native vector environment: N hoppers stepped together in Rust."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from . import _core
from ._core import VecEnv as CoreVecEnv
from .env import (
    DEFAULT_RENDER_SIZE,
    DEFAULT_RESIDUAL_BASE,
    DEFAULT_RESIDUAL_SCALE,
    OBS_HIGH,
    OBS_LOW,
    RENDER_FPS,
    CoreOptions,
    JsonPickled,
    check_modes,
    check_render_size,
    check_version_args,
    rust_seed,
)
from .render import render_frame
from .scenarios import ScenarioLike, scenario_json

try:  # gymnasium >= 1.1
    from gymnasium.vector import AutoresetMode

    _NEXT_STEP: Any = AutoresetMode.NEXT_STEP
except ImportError:  # pragma: no cover - gymnasium 1.0 has next-step autoreset only
    _NEXT_STEP = "next_step"


def vector_rust_seeds(
    seed: int | Sequence[int | None] | NDArray[np.integer[Any]] | None,
    options: dict[str, Any] | None,
    seeded: NDArray[np.bool_],
) -> tuple[list[int | None], NDArray[np.bool_] | None]:
    """The Rust seed of every sub-environment (None: continue its stream) and the
    reset mask, from a vector `reset`'s arguments, as `SyncVectorEnv` seeds: an int s
    gives sub-environment i the seed s + i, a list or an integer array one seed each.
    Marks the seeded sub-environments in `seeded`."""
    n = len(seeded)
    if seed is None:
        seeds: list[int | None] = [None] * n
    elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        seeds = [int(seed) + i for i in range(n)]
    elif isinstance(seed, np.ndarray):
        # As gymnasium's vector envs: an integer array gives one seed each.
        if seed.dtype.kind not in "iu" or seed.ndim != 1:
            raise TypeError(f"a seed array must be 1-D of integers, got dtype {seed.dtype}, shape {seed.shape}")
        seeds = [int(s) for s in seed]
        if len(seeds) != n:
            raise ValueError(
                f"If seeds are passed as a list the length must match num_envs={n} but got length={len(seeds)}."
            )
    elif isinstance(seed, Sequence) and not isinstance(seed, str):
        seeds = list(seed)
        if len(seeds) != n:
            raise ValueError(
                f"If seeds are passed as a list the length must match num_envs={n} but got length={len(seeds)}."
            )
    else:
        raise TypeError(f"seed must be None, an int, a list of ints or an integer array, got {type(seed).__name__}")
    mask = None
    if options is not None and "reset_mask" in options:
        mask = options["reset_mask"]
        if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
            raise TypeError("options['reset_mask'] must be a numpy array of dtype bool")
        if mask.shape != (n,):
            raise ValueError(f"options['reset_mask'] must have shape ({n},), got {mask.shape}")
    rust_seeds: list[int | None] = []
    for i, s in enumerate(seeds):
        if mask is not None and not mask[i]:
            rust_seeds.append(None)
        elif s is not None or not seeded[i]:
            # The single environment's seeding: np_random from the seed, the Rust
            # seed drawn from it.
            rng, _ = seeding.np_random(s)
            rust_seeds.append(rust_seed(rng))
            seeded[i] = True
        else:
            rust_seeds.append(None)
    return rust_seeds, mask


#: What `step` returns: observations, rewards, terminations, truncations, info.
VectorStep = tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]]


class VectorEnvMethods(CoreOptions, JsonPickled):
    """What the planar and the 3-D native vector environments share over their Rust
    core: per-sub-environment snapshots and base settings, and pickling through the
    core's JSON (every sub-environment's state, RNG and pending autoreset; not recorded
    paths, the next step records a new one), and reset and step over the core. A
    subclass names its core's ``from_json`` as `_core_from_json`."""

    _core: Any
    _seeded: Any
    _last_failure: list[str | None]
    num_envs: int
    render_mode: str | None

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | NDArray[np.integer[Any]] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Resets all sub-environments (or those in `options["reset_mask"]`)."""
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            # gym.vector.VectorEnv, next in the subclasses' order, seeds np_random.
            super().reset(seed=int(seed))  # type: ignore[misc]
        rust_seeds, mask = vector_rust_seeds(seed, options, self._seeded)
        obs = self._core.reset(rust_seeds, mask)
        for i in range(self.num_envs):
            if mask is None or mask[i]:
                self._last_failure[i] = None
        return obs, {}

    def step(self, actions: Any) -> VectorStep:
        a = np.asarray(actions)
        if a.dtype.kind not in "fiu":
            raise TypeError(f"actions must be numeric, got an array of dtype {a.dtype}")
        if a.shape not in ((self.num_envs, 1), (self.num_envs,)):
            raise ValueError(f"actions must have shape ({self.num_envs}, 1) or ({self.num_envs},), got shape {a.shape}")
        out: VectorStep = self._core.step(np.ascontiguousarray(a, dtype=np.float64).reshape(self.num_envs))
        if self.render_mode is not None:
            # The failures of this step, for render().
            self._last_failure = [str(f) or None for f in out[4]["failure"]]
        return out

    def base_action(self, index: int) -> float:
        """The base policy's setting at sub-environment `index`'s apex, m (0 outside
        the residual mode or a running episode)."""
        return float(self._core.base_action(index))

    def get_state(self, index: int) -> str:
        """JSON snapshot of sub-environment `index` (as the single environment's
        `get_state`)."""
        return str(self._core.get_state(index))

    def set_state(self, index: int, state: str) -> None:
        """Restores sub-environment `index`, refusing a snapshot as the single
        environment's `set_state` does; the snapshot of an ended episode is autoreset
        on the next step."""
        self._core.set_state(index, state)
        self._seeded[index] = True


class VectorPneumaticHopperEnv(VectorEnvMethods, gym.vector.VectorEnv):
    """`num_envs` copies of :class:`hopper_env.PneumaticHopperEnv` stepped in Rust.

    `step` releases the GIL and steps all sub-environments on `num_threads` threads
    (default: one per core). Autoreset is gymnasium's next-step mode: a sub-environment
    whose episode ended in the previous step is reset in this one (its action is
    ignored) and returns its reset observation with reward 0 and both flags False.

    Returns numpy arrays only: observations `(num_envs, 16)` float32, rewards float64,
    `terminated` and `truncated` bool, and `info` as a dict of arrays with
    gymnasium's `_key` masks (False for sub-environments reset in that step, whose
    values are 0): the float64 and bool entries of the single environment's info, and
    `failure` as a fixed-width unicode array (`""` when the hop did not fail).
    `failure_detail` is not included.

    Seeding follows `SyncVectorEnv`: `reset(seed=s)` seeds sub-environment i with
    `s + i`, a list gives one seed each; sub-environment i then behaves bit for bit
    like `PneumaticHopperEnv` reset with the same seed and given the same actions.

    Arguments: `num_envs`, and `scenario`, `overrides`, `action_mode`, `render_mode`,
    `render_size`, `env_version`, `lost_hop_cost`, `residual_base`, `residual_scale` as
    for the single environment; `num_threads` (None: one per core this process may use,
    its affinity mask and CPU quota counted). In the residual mode every sub-environment
    calls its base policy in Rust, in its own thread.
    `gym.make_vec("hopper_env/PneumaticHopper-v1", ...)` passes `env_version=1`.
    """

    _core: CoreVecEnv

    metadata: dict[str, Any] = {
        "render_modes": ["rgb_array"],
        "render_fps": RENDER_FPS,
        "autoreset_mode": _NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        scenario: ScenarioLike = "vertical",
        overrides: Mapping[str, Any] | None = None,
        action_mode: str = "metres",
        render_mode: str | None = None,
        render_size: tuple[int, int] = DEFAULT_RENDER_SIZE,
        num_threads: int | None = None,
        env_version: int = 0,
        lost_hop_cost: float | None = None,
        residual_base: str = DEFAULT_RESIDUAL_BASE,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
    ) -> None:
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool):
            raise TypeError(f"num_envs must be an int, got {type(num_envs).__name__}")
        if num_threads is not None and (not isinstance(num_threads, (int, np.integer)) or num_threads < 1):
            raise ValueError(f"num_threads must be None or a positive int, got {num_threads!r}")
        check_modes(render_mode, action_mode, self.metadata["render_modes"])
        version = check_version_args(env_version, residual_base)
        self.render_mode = render_mode
        self.render_size = check_render_size(render_size)
        self._scenario_json = scenario_json(scenario, overrides)
        self._core = _core.VecEnv(
            self._scenario_json,
            int(num_envs),
            action_mode,
            num_threads=int(num_threads or 0),
            record_path=render_mode is not None,
            env_version=version,
            lost_hop_cost=lost_hop_cost,
            residual_base=residual_base,
            residual_scale=residual_scale,
        )
        self.num_envs = int(num_envs)
        lo, hi = self._core.action_bounds()
        self.single_action_space = spaces.Box(low=np.float32(lo), high=np.float32(hi), shape=(1,), dtype=np.float32)
        self.single_observation_space = spaces.Box(low=OBS_LOW, high=OBS_HIGH, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._seeded = np.zeros(self.num_envs, dtype=bool)
        cfg = json.loads(self._core.config_json())
        self._l_max = float(cfg["plant"]["l_max"])
        self._d_hip = float(cfg["plant"]["d_hip"])
        sc = json.loads(self._core.scenario_json())
        heights = [float(sc["initial"]["y0"]) + float(sc["initial"].get("y0_jitter", 0.0))]
        heights += [float(h) for h in self._core.targets(0)[:, 0]]
        if sc.get("random_targets"):
            heights.append(float(sc["random_targets"]["y_max"]))
        self._y_top = max(max(heights), self._l_max + self._d_hip + 0.1) + 0.2
        self._last_failure: list[str | None] = [None] * self.num_envs

    def render(self) -> tuple[NDArray[np.uint8], ...] | None:
        """One frame per sub-environment (as `SyncVectorEnv.render`)."""
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                'You can specify the render_mode at initialization, e.g. render_mode="rgb_array"'
            )
            return None
        frames = []
        for i in range(self.num_envs):
            obs = self._core.true_observation(i)
            frames.append(
                render_frame(
                    state=self._core.sim_state(i),
                    path=self._core.last_path(i),
                    target_height=float(obs[4]),
                    l_max=self._l_max,
                    d_hip=self._d_hip,
                    y_top=self._y_top,
                    size=self.render_size,
                    hop=self._core.hop_index(i),
                    max_hops=self._core.max_hops,
                    apex_height=None if self._last_failure[i] else float(obs[0]),
                    failure=self._last_failure[i],
                )
            )
        return tuple(frames)

    @property
    def core(self) -> CoreVecEnv:
        """The Rust vector environment."""
        return self._core

    @staticmethod
    def _core_from_json(text: str) -> CoreVecEnv:
        return _core.VecEnv.from_json(text)
