"""Tuned height controllers: parametrised families whose parameters ``hopper-bench tune``
finds by CMA-ES, and the loader of a tuned parameter file (``--policy tuned:PATH``).

Every family is one law evaluated on a batch of observations, one parameter vector a
row, so that tuning (hundreds of sub-environments of the vector environment at once)
and scoring (one environment) run the same arithmetic and get the same bits. See
docs/harness.md, Tuned controllers, for the laws and the file format.

With e_k = y_max^k - y_d^k, the apex error of the hop that just ended (0 before the
first hop), and r = y_d^{k+1} - Y_REF, the target of the coming hop about Y_REF:

- ``apex_feedback``: L_set = a + b r + e xdot_d^{k+1} + d e_k + z_k, with the integral
  z_k = z_{k-1} + c e_k. No model: a feedforward from the targets, and integral and
  proportional action on the apex error.
- ``model_correction``: L_set = base(obs) + offset + slope r + speed xdot_d^{k+1}
  + p e_k + z_k, z_k = z_{k-1} + i e_k: a model-based baseline (``exact_td_1d`` by
  default) plus an affine correction in the targets and the apex error, and an
  integral one.

The setting is clipped to [L_SET_MIN, L_SET_MAX] and the integral to plus or minus the
width of that range (anti-windup).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _core, strict_json

# The seed rule lives in bench/seeds.py; its constants stay importable from here.
from .bench.seeds import SCORED_SEEDS as SCORED_SEEDS
from .bench.seeds import TRAIN_SEED_MIN as TRAIN_SEED_MIN
from .bench.seeds import seed_set

#: The leg-setting range of the shipped scenarios (docs/environment.md, Action), m: the
#: core's action box in metres on the nominal plant of ``vertical``.
L_SET_MIN, L_SET_MAX = _core.Env(_core.builtin_scenario("vertical"), "metres").action_bounds()
#: Reference apex height of the feedforward terms, m.
Y_REF = 0.5
#: Format tag of a tuned parameter file.
FILE_FORMAT = "hopper_env.tuned/1"

_Y_MAX = _core.OBS_NAMES.index("y_max")
_Y_D_NEXT = _core.OBS_NAMES.index("y_d_next")
_XDOT_D_NEXT = _core.OBS_NAMES.index("xdot_d_next")


@dataclasses.dataclass(frozen=True)
class Family:
    """A controller family: parameter names, the starting point of the search and the
    scale of each parameter (CMA-ES searches (p - x0) / scale with unit steps)."""

    name: str
    params: tuple[str, ...]
    x0: tuple[float, ...]
    scale: tuple[float, ...]
    summary: str
    #: A baseline the law corrects, or None for a model-free law.
    base: str | None = None

    def to_params(self, x: Sequence[float]) -> dict[str, float]:
        """Parameters by name from a point of the search space."""
        return {n: float(x0 + s * v) for n, x0, s, v in zip(self.params, self.x0, self.scale, x)}


# Starting points: the steady setting that holds 0.5 m on the vertical scenario and its
# slope against the target (from exact_td_1d), and a small integral gain.
FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family(
            "apex_feedback",
            ("a", "b", "c", "d", "e"),
            (0.275, -0.11, 0.1, 0.0, 0.0),
            (0.005, 0.1, 0.05, 0.05, 0.005),
            "a + b (y_d^{k+1} - Y_REF) + e xdot_d^{k+1} + d e_k + z_k, z_k = z_{k-1} + c e_k",
        ),
        Family(
            "model_correction",
            ("offset", "slope", "speed", "p", "i"),
            (0.0, 0.0, 0.0, 0.0, 0.0),
            (0.002, 0.05, 0.002, 0.05, 0.05),
            "base(obs) + offset + slope (y_d^{k+1} - Y_REF) + speed xdot_d^{k+1} + p e_k + z_k, z_k = z_{k-1} + i e_k",
            base="exact_td_1d",
        ),
    )
}


def family(name: str) -> Family:
    if name not in FAMILIES:
        raise ValueError(f"unknown controller family '{name}'; known: {', '.join(FAMILIES)}")
    return FAMILIES[name]


class BatchController:
    """One family's law on `n` observations at once, row j with parameters ``params[j]``.

    `act` takes the float32 observations, shape (n, OBS_DIM), and returns the settings
    (m), shape (n,); `reset` starts new episodes (all rows, or those in `mask`).
    """

    def __init__(self, fam: Family, params: NDArray[np.float64]) -> None:
        params = np.asarray(params, dtype=np.float64)
        if params.ndim != 2 or params.shape[1] != len(fam.params):
            raise ValueError(f"params must have shape (n, {len(fam.params)}) for {fam.name}, got {params.shape}")
        if not np.all(np.isfinite(params)):
            raise ValueError(f"parameters of {fam.name} must be finite")
        self.family = fam
        self.n = params.shape[0]
        self._p = params.T.copy()
        self._bases: list[Any] = []
        if fam.base is not None:
            from . import baselines

            self._bases = [baselines.make(fam.base) for _ in range(self.n)]
        self._prev_target = np.zeros(self.n)
        self._has_prev = np.zeros(self.n, dtype=bool)
        self._z = np.zeros(self.n)

    def reset(self, mask: NDArray[np.bool_] | None = None) -> None:
        rows = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        self._has_prev[rows] = False
        self._z[rows] = 0.0
        for j in rows:
            if self._bases:
                self._bases[j].reset()

    def act(self, obs: NDArray[Any]) -> NDArray[np.float64]:
        obs64 = np.asarray(obs, dtype=np.float64).reshape(self.n, -1)
        y_max = obs64[:, _Y_MAX]
        y_d_next = obs64[:, _Y_D_NEXT]
        xdot_d_next = obs64[:, _XDOT_D_NEXT]
        err = np.where(self._has_prev, y_max - self._prev_target, 0.0)
        r = y_d_next - Y_REF
        width = L_SET_MAX - L_SET_MIN
        if self.family.base is None:
            a, b, c, d, e = self._p
            self._z = np.clip(self._z + c * err, -width, width)
            u = a + b * r + e * xdot_d_next + d * err + self._z
        else:
            offset, slope, speed, p, i = self._p
            self._z = np.clip(self._z + i * err, -width, width)
            base = np.array([float(self._bases[j](obs64[j])) for j in range(self.n)])
            u = base + offset + slope * r + speed * xdot_d_next + p * err + self._z
        self._prev_target = y_d_next
        self._has_prev[:] = True
        return np.asarray(np.clip(u, L_SET_MIN, L_SET_MAX), dtype=np.float64)


class TunedPolicy:
    """A tuned controller as a harness policy: one environment, settings in metres.

    ``train_seeds`` are the seeds it was tuned on: the harness refuses to score them.
    """

    action_mode = "metres"
    needs_env = False

    def __init__(
        self, family_name: str, parameters: Mapping[str, float], train_seeds: Sequence[int] = (), name: str = ""
    ) -> None:
        self.family = family(family_name)
        missing = [p for p in self.family.params if p not in parameters]
        extra = [p for p in parameters if p not in self.family.params]
        if missing or extra:
            raise ValueError(
                f"parameters of {family_name} are {', '.join(self.family.params)}; "
                f"missing: {', '.join(missing) or 'none'}, unknown: {', '.join(extra) or 'none'}"
            )
        values = [parameters[p] for p in self.family.params]
        for p, v in zip(self.family.params, values):
            if not strict_json.is_finite_number(v):
                raise ValueError(f"parameter {p} of {family_name} must be a finite number, got {v!r}")
        self.parameters = {p: float(v) for p, v in zip(self.family.params, values)}
        self.train_seeds = seed_set(train_seeds, "train_seeds")
        self.name = name or family_name
        self._batch = BatchController(self.family, np.array([values], dtype=np.float64))

    def reset(self) -> None:
        self._batch.reset()

    def __call__(self, obs: Any) -> float:
        return float(self._batch.act(np.asarray(obs).reshape(1, -1))[0])

    def __repr__(self) -> str:
        return f"TunedPolicy({self.family.name!r}, {self.parameters!r})"


def load(path: str | Path) -> TunedPolicy:
    """The policy of a parameter file written by ``hopper-bench tune``. A missing or
    malformed file is a ValueError naming the file and the field."""
    p = Path(path)
    doc = strict_json.load_file(p, "tuned parameter file")
    if not isinstance(doc, dict) or doc.get("format") != FILE_FORMAT:
        raise ValueError(f"{p} is not a tuned parameter file (field 'format' must be '{FILE_FORMAT}')")
    for key, kind in (("family", str), ("parameters", dict), ("train_seeds", list)):
        if not isinstance(doc.get(key), kind):
            raise ValueError(f"tuned parameter file {p}: field '{key}' must be a {kind.__name__}")
    try:
        return TunedPolicy(doc["family"], doc["parameters"], doc["train_seeds"], name=p.stem)
    except ValueError as e:
        raise ValueError(f"tuned parameter file {p}: {e}") from None
