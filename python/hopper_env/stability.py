"""Stability of a height controller in vertical hopping: the apex-to-apex return map on
the true plant (see docs/baselines.md, Stability)::

    from hopper_env.stability import return_map
    m = return_map("paper_1d", 0.50)
    m.eigenvalues          # array([-1.494+0.j, 0.357+0.j]): period-2 unstable

The state is (apex height y_max, previous touch-down leg length l_td), both in m; the
map is evaluated at its period-1 fixed point, found by Newton's method, and its
Jacobian by central differences.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from .baselines import BaselinePolicy, plant_overrides_json
from .scenarios import ScenarioLike, scenario_json


@dataclasses.dataclass(frozen=True)
class ReturnMap:
    """The return map of a controller at its period-1 fixed point."""

    #: Names of the state components, in order ("y_max", "l_td"), m.
    state_names: tuple[str, ...]
    #: The fixed point (y_max*, l_td*), m.
    fixed_point: tuple[float, float]
    #: The controller's setting at the fixed point, m.
    setting: float
    #: dF/dx at the fixed point, shape (2, 2), rows and columns in state order.
    jacobian: NDArray[np.float64]
    #: Eigenvalues of the Jacobian, complex, largest modulus first.
    eigenvalues: NDArray[np.complex128]
    #: |F(x*) - x*| at the returned fixed point, m.
    residual: float
    #: Newton iterations taken.
    iterations: int

    @property
    def dominant(self) -> complex:
        """The eigenvalue of largest modulus."""
        return complex(self.eigenvalues[0])

    @property
    def stable(self) -> bool:
        """Every eigenvalue inside the unit circle."""
        return bool(np.all(np.abs(self.eigenvalues) < 1.0))


def return_map(
    policy: str | BaselinePolicy,
    target: float,
    scenario: ScenarioLike = "vertical",
    params: Mapping[str, Any] | None = None,
    step: float | None = None,
    settle_hops: int | None = None,
) -> ReturnMap:
    """The return map of the model baseline ``policy`` (a name, or a policy from
    ``baselines.make``, whose ``params`` are used unless given here) hopping vertically
    at the apex height ``target`` m on the plant of ``scenario`` (its overrides; its
    target profile and noise are replaced). ``params``: plant overrides the model is
    told (default: the nominal plant). ``step``: central-difference half-step, m
    (default 1e-4); ``settle_hops``: hops run before the map's template apex (30)."""
    if isinstance(policy, BaselinePolicy):
        if params is None:
            params = policy.params
        policy = policy.name
    if not isinstance(policy, str):
        raise TypeError(f"policy must be a baseline name or a baselines.make policy, got {type(policy).__name__}")
    plant_json = None if params is None else plant_overrides_json(params)
    names, fp, setting, jac, eig, residual, iterations = _core.return_map(
        policy, target, scenario_json(scenario), plant_json, step, settle_hops
    )
    return ReturnMap(
        state_names=tuple(names),
        fixed_point=(fp[0], fp[1]),
        setting=setting,
        jacobian=np.array(jac, dtype=np.float64),
        eigenvalues=np.array([complex(re, im) for re, im in eig], dtype=np.complex128),
        residual=residual,
        iterations=iterations,
    )
