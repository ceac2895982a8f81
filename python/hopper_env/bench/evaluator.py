"""The tuning evaluator: mean tracking scores of many candidate parameter vectors,
each generation one batched rollout per scenario (docs/harness.md, Tuned controllers).

``tune`` asks an evaluator for scores; the local one is here, the Ray engine's
(``engine_ray.RayEvaluator``) splits the candidates over tasks that run this one.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hopper_env.bench.metrics import compute_metrics
from hopper_env.bench.provenance import scenario_hash
from hopper_env.scenarios import resolve_scenario

#: Setting given to sub-environments whose episode has ended (their action is not used
#: for the cost), m.
_IDLE_SETTING = 0.27


class Evaluator:
    """Mean tracking scores of many candidates on fixed scenarios and training seeds,
    one vector environment per scenario, reused across generations."""

    def __init__(self, family_name: str, scenarios: Sequence[str], seeds: Sequence[int], popsize: int) -> None:
        from hopper_env import VectorPneumaticHopper3DEnv, VectorPneumaticHopperEnv, tuned
        from hopper_env.scenarios import scenario_model

        self.family = tuned.family(family_name)
        self.seeds = list(seeds)
        self.popsize = popsize
        self.cells: list[tuple[str, str, int, int]] = []  # name, hash, skip, scheduled hops
        self._envs = []
        for spec in scenarios:
            name, text = resolve_scenario(spec)
            sc = json.loads(text)
            # A 3-D scenario is tuned on the 3-D plant (its policies read obs[:16] as planar).
            make = VectorPneumaticHopper3DEnv if scenario_model(text) == "3d" else VectorPneumaticHopperEnv
            venv = make(popsize * len(self.seeds), scenario=sc, action_mode="metres")
            self._envs.append(venv)
            hops = len(venv.core.targets(0))
            self.cells.append((name, scenario_hash(text), int(sc.get("skip_hops", 0)), hops))

    def scores(self, params: NDArray[np.float64]) -> NDArray[np.float64]:
        """Tracking score (cm) of each candidate (rows of `params`), shape
        (candidates, scenarios, seeds)."""
        from hopper_env import tuned

        p = np.asarray(params, dtype=np.float64)
        if p.shape[0] != self.popsize:
            raise ValueError(f"{p.shape[0]} candidates for an evaluator of popsize {self.popsize}")
        s = len(self.seeds)
        rows = np.repeat(p, s, axis=0)
        out = np.empty((self.popsize, len(self._envs), s))
        for c, (venv, (_, _, skip, hops)) in enumerate(zip(self._envs, self.cells)):
            ctrl = tuned.BatchController(self.family, rows)
            scores = rollout(venv, ctrl, self.seeds * self.popsize, skip, hops)
            out[:, c, :] = np.asarray(scores).reshape(self.popsize, s)
        return out

    def close(self) -> None:
        for v in self._envs:
            v.close()


def rollout(venv: Any, ctrl: Any, seeds: Sequence[int], skip: int, hops: int) -> list[float]:
    """One episode in every sub-environment of `venv` (sub-environment i on seed
    ``seeds[i]``) under the batch controller `ctrl`; the tracking score of each."""
    n = venv.num_envs
    obs, _ = venv.reset(seed=list(seeds))
    ctrl.reset()
    done = np.zeros(n, dtype=bool)
    rows: list[list[dict[str, Any]]] = [[] for _ in range(n)]
    while not done.all():
        act = ctrl.act(obs)
        act[done] = _IDLE_SETTING
        obs, _r, term, trunc, info = venv.step(act)
        live = np.flatnonzero(~done)
        for i in live:
            rows[i].append(
                {
                    "error": float(info["error"][i]),
                    "target_height": float(info["target_height"][i]),
                    "speed": float(info["speed"][i]),
                    "target_speed": float(info["target_speed"][i]),
                    "failure": str(info["failure"][i]),
                }
            )
        done[live] |= term[live] | trunc[live]
    out = []
    for r in rows:
        score = compute_metrics(r, skip, total_hops=hops)["tracking_score_cm"]
        out.append(math.inf if score is None else float(score))
    return out
