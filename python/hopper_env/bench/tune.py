"""``hopper-bench tune``: CMA-ES over a controller family's parameters on training seeds.

A generation is one batched rollout per scenario: a vector environment of
popsize x seeds sub-environments, row j running candidate j // seeds on training seed
j % seeds. A candidate's cost is its mean tracking score (docs/ci.md, Tracking score)
over the scenario x seed cells, computed by the harness's own ``compute_metrics``.
See docs/harness.md, Tuned controllers.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hopper_env.bench.errors import HarnessError
from hopper_env.bench.metrics import compute_metrics
from hopper_env.bench.output import atomic_write
from hopper_env.bench.provenance import git_commit, scenario_hash, versions
from hopper_env.bench.scenario import resolve_scenario

#: Setting given to sub-environments whose episode has ended (their action is not used
#: for the cost), m.
_IDLE_SETTING = 0.27


@dataclasses.dataclass
class TuneResult:
    document: dict[str, Any]
    curve: list[dict[str, float]]


class Evaluator:
    """Mean tracking scores of many candidates on fixed scenarios and training seeds,
    one vector environment per scenario, reused across generations."""

    def __init__(self, family_name: str, scenarios: Sequence[str], seeds: Sequence[int], popsize: int) -> None:
        from hopper_env import VectorPneumaticHopperEnv, tuned

        self.family = tuned.family(family_name)
        self.seeds = list(seeds)
        self.popsize = popsize
        self.cells: list[tuple[str, str, int, int]] = []  # name, hash, skip, scheduled hops
        self._envs = []
        for spec in scenarios:
            name, text = resolve_scenario(spec)
            sc = json.loads(text)
            venv = VectorPneumaticHopperEnv(popsize * len(self.seeds), scenario=sc, action_mode="metres")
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


def check_train_seeds(seeds: Sequence[int]) -> None:
    from hopper_env import tuned

    low = sorted(s for s in seeds if s < tuned.TRAIN_SEED_MIN)
    if low:
        raise HarnessError(
            f"--train-seeds must be >= {tuned.TRAIN_SEED_MIN}: seeds "
            f"{tuned.SCORED_SEEDS.start}-{tuned.SCORED_SEEDS.stop - 1} are the scored ones, "
            f"never tuned on (got {', '.join(map(str, low))})"
        )
    if len(set(seeds)) != len(seeds):
        raise HarnessError("--train-seeds lists a seed twice")


def tune(
    family_name: str,
    scenarios: Sequence[str],
    train_seeds: Sequence[int],
    generations: int,
    popsize: int,
    cma_seed: int = 1,
    sigma0: float = 1.0,
    progress: bool = True,
    engine: str = "local",
    address: str | None = None,
    workers: int | None = None,
) -> TuneResult:
    """Runs CMA-ES and returns the parameter document and the per-generation curve.
    On ``engine="ray"`` each generation's candidates are Ray tasks (`address`: the
    cluster, None for a local instance of `workers` CPUs); the document is the same."""
    try:
        import cma
    except ImportError:
        raise HarnessError("tune needs the cma package: pip install 'hopper_env[tune]'") from None
    check_train_seeds(train_seeds)
    if generations < 1:
        raise HarnessError(f"--generations must be at least 1, got {generations}")
    if popsize < 2:
        raise HarnessError(f"--popsize must be at least 2, got {popsize}")
    if not (math.isfinite(sigma0) and sigma0 > 0):
        raise HarnessError(f"--sigma0 must be a positive number, got {sigma0}")
    if not 1 <= cma_seed < 2**32:
        raise HarnessError(f"--cma-seed must be in [1, 2^32), got {cma_seed}")
    if engine not in ("local", "ray"):
        raise HarnessError(f"unknown engine '{engine}'; known: local, ray")
    if engine == "local" and address is not None:
        raise HarnessError("--address is for --engine ray")
    ev: Any
    try:
        if engine == "ray":
            from hopper_env.bench.engine_ray import RayEvaluator

            ev = RayEvaluator(family_name, scenarios, train_seeds, popsize, address, workers)
        else:
            ev = Evaluator(family_name, scenarios, train_seeds, popsize)
    except ValueError as e:
        raise HarnessError(str(e)) from None
    fam = ev.family
    opts = {"popsize": popsize, "seed": cma_seed, "maxiter": generations, "verbose": -9, "tolx": 0, "tolfun": 0}
    es = cma.CMAEvolutionStrategy([0.0] * len(fam.params), sigma0, opts)
    bar = _bar(generations, progress)
    curve: list[dict[str, float]] = []
    best_x: list[float] | None = None
    best_f = math.inf
    best_cells: NDArray[np.float64] | None = None
    t0 = time.monotonic()
    try:
        for g in range(1, generations + 1):
            xs = es.ask()
            params = np.array([list(fam.to_params(x).values()) for x in xs])
            cells = ev.scores(params)
            f = cells.reshape(popsize, -1).mean(axis=1)
            es.tell(xs, [float(v) for v in f])
            j = int(np.argmin(f))
            if f[j] < best_f:
                best_f, best_x, best_cells = float(f[j]), [float(v) for v in xs[j]], cells[j]
            curve.append(
                {
                    "generation": g,
                    "evaluations": g * popsize,
                    "best_cm": float(f[j]),
                    "median_cm": float(np.median(f)),
                    "best_so_far_cm": best_f,
                    "sigma": float(es.sigma),
                }
            )
            bar(best_f)
    finally:
        bar(None)
        ev.close()
    wall = time.monotonic() - t0
    assert best_x is not None and best_cells is not None
    doc: dict[str, Any] = {
        "format": "hopper_env.tuned/1",
        "family": fam.name,
        "law": fam.summary,
        "base": fam.base,
        "parameters": fam.to_params(best_x),
        "objective": "mean tracking_score_cm over scenarios x train_seeds (docs/ci.md, Tracking score)",
        "best_score_cm": best_f,
        "best_cells_cm": {
            name: dict(zip(map(str, ev.seeds), (float(v) for v in best_cells[c])))
            for c, (name, _, _, _) in enumerate(ev.cells)
        },
        "scenarios": [name for name, _, _, _ in ev.cells],
        "scenario_hashes": {name: h for name, h, _, _ in ev.cells},
        "train_seeds": list(ev.seeds),
        "generations": generations,
        "popsize": popsize,
        "cma_seed": cma_seed,
        "sigma0": sigma0,
        "x0": dict(zip(fam.params, fam.x0)),
        "scale": dict(zip(fam.params, fam.scale)),
        "best_per_generation_cm": [c["best_cm"] for c in curve],
        "wall_time_s": round(wall, 3),
        "versions": versions("cma", "numpy", "gymnasium"),
        "git_commit": git_commit(),
    }
    return TuneResult(doc, curve)


def _bar(total: int, enabled: bool) -> Callable[[float | None], None]:
    if not enabled:
        return lambda best: None
    try:
        from tqdm import tqdm
    except ImportError:
        return lambda best: None
    bar = tqdm(total=total, unit="gen", desc="tune", leave=False)

    def update(best: float | None) -> None:
        if best is None:
            bar.close()
            return
        bar.set_postfix(best_cm=f"{best:.4f}")
        bar.update(1)

    return update


def curve_csv(curve: Sequence[dict[str, float]]) -> str:
    cols = ("generation", "evaluations", "best_cm", "median_cm", "best_so_far_cm", "sigma")
    lines = [",".join(cols)] + [",".join(repr(c[k]) for k in cols) for c in curve]
    return "\n".join(lines) + "\n"


def curve_png(curve: Sequence[dict[str, float]], title: str) -> bytes:
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = [c["generation"] for c in curve]
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    ax.plot(g, [c["median_cm"] for c in curve], color="0.6", label="generation median")
    ax.plot(g, [c["best_cm"] for c in curve], color="tab:blue", alpha=0.6, label="generation best")
    ax.plot(g, [c["best_so_far_cm"] for c in curve], color="tab:red", label="best so far")
    ax.set_yscale("log")
    ax.set_xlabel("generation")
    ax.set_ylabel("mean tracking score (cm)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def write_outputs(result: TuneResult, out: Path) -> list[Path]:
    """The parameter JSON at `out`, the curve as CSV and PNG beside it (same stem)."""
    if out.suffix != ".json":
        raise HarnessError(f"--out must name a .json file, got {out}")
    paths = [out, out.with_suffix(".csv")]
    atomic_write(out, json.dumps(result.document, indent=2, allow_nan=False) + "\n")
    atomic_write(paths[1], curve_csv(result.curve))
    try:
        png = curve_png(
            result.curve, f"CMA-ES, {result.document['family']} on {', '.join(result.document['scenarios'])}"
        )
    except ImportError:
        return paths
    atomic_write(out.with_suffix(".png"), png)
    return [*paths, out.with_suffix(".png")]
