"""``hopper-bench tune``: CMA-ES over a controller family's parameters on training seeds.

A generation is one batched rollout per scenario (bench/evaluator.py): a vector
environment of popsize x seeds sub-environments, row j running candidate j // seeds on
training seed j % seeds. A candidate's cost is its mean tracking score (docs/ci.md, Tracking score)
over the scenario x seed cells, computed by the harness's own ``compute_metrics``.
See docs/harness.md, Tuned controllers.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hopper_env.bench import extras, memory
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.evaluator import Evaluator
from hopper_env.bench.extras import require
from hopper_env.bench.output import FilesOwner
from hopper_env.bench.provenance import git_commit, versions
from hopper_env.bench.seeds import check_training_seeds


@dataclasses.dataclass
class TuneResult:
    document: dict[str, Any]
    curve: list[dict[str, float]]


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
    cma = require("tune needs the cma package", "tune", "cma")
    _check(train_seeds, generations, popsize, sigma0, cma_seed, engine, address)
    # A popsize in range may not fit: refused before the vector environments are built.
    memory.check_tune(popsize, len(train_seeds), _hops(scenarios))
    ev = _evaluator(engine, family_name, scenarios, train_seeds, popsize, address, workers)
    fam = ev.family
    opts = {"popsize": popsize, "seed": cma_seed, "maxiter": generations, "verbose": -9, "tolx": 0, "tolfun": 0}
    es = cma.CMAEvolutionStrategy([0.0] * len(fam.params), sigma0, opts)
    t0 = time.monotonic()
    try:
        search = _search(es, ev, generations, popsize, progress)
    finally:
        ev.close()
    wall = time.monotonic() - t0
    doc: dict[str, Any] = {
        "format": "hopper_env.tuned/1",
        "family": fam.name,
        "law": fam.summary,
        "base": fam.base,
        "parameters": fam.to_params(search.best_x),
        "objective": "mean tracking_score_cm over scenarios x train_seeds (docs/ci.md, Tracking score)",
        "best_score_cm": search.best_f,
        "best_cells_cm": {
            name: dict(zip(map(str, ev.seeds), (float(v) for v in search.best_cells[c])))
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
        "best_per_generation_cm": [c["best_cm"] for c in search.curve],
        "wall_time_s": round(wall, 3),
        "versions": versions("cma", "numpy", "gymnasium"),
        "git_commit": git_commit(),
    }
    return TuneResult(doc, search.curve)


def _check(
    train_seeds: Sequence[int],
    generations: int,
    popsize: int,
    sigma0: float,
    cma_seed: int,
    engine: str,
    address: str | None,
) -> None:
    check_training_seeds(train_seeds, "--train-seeds", "tuned")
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


def _hops(scenarios: Sequence[str]) -> list[int]:
    """Each scenario's hop count, from a vector environment of one (as the evaluator's)."""
    from hopper_env import VectorPneumaticHopper3DEnv, VectorPneumaticHopperEnv
    from hopper_env.scenarios import resolve_scenario, scenario_model

    hops = []
    try:
        for spec in scenarios:
            _, text = resolve_scenario(spec)
            make = VectorPneumaticHopper3DEnv if scenario_model(text) == "3d" else VectorPneumaticHopperEnv
            venv = make(1, scenario=json.loads(text), action_mode="metres")
            hops.append(len(venv.core.targets(0)))
            venv.close()
    except ValueError as e:
        raise HarnessError(str(e)) from None
    return hops


def _evaluator(
    engine: str,
    family_name: str,
    scenarios: Sequence[str],
    train_seeds: Sequence[int],
    popsize: int,
    address: str | None,
    workers: int | None,
) -> Any:
    """The evaluator of `engine`: the local one, or the Ray engine's around it."""
    try:
        if engine == "ray":
            from hopper_env.bench.engine_ray import RayEvaluator

            return RayEvaluator(family_name, scenarios, train_seeds, popsize, address, workers)
        return Evaluator(family_name, scenarios, train_seeds, popsize)
    except ValueError as e:
        raise HarnessError(str(e)) from None


@dataclasses.dataclass
class _Search:
    best_x: list[float]
    best_f: float
    best_cells: NDArray[np.float64]
    curve: list[dict[str, float]]


def _search(es: Any, ev: Any, generations: int, popsize: int, progress: bool) -> _Search:
    """The CMA-ES loop: `generations` of ask, score on `ev`, tell; the best candidate
    seen and the per-generation curve."""
    bar = extras.progress(generations, progress, "gen", "tune")
    curve: list[dict[str, float]] = []
    best_x: list[float] | None = None
    best_f = math.inf
    best_cells: NDArray[np.float64] | None = None
    try:
        for g in range(1, generations + 1):
            xs = es.ask()
            params = np.array([list(ev.family.to_params(x).values()) for x in xs])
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
            bar.set_postfix(best_cm=f"{best_f:.4f}")
            bar.update(1)
    finally:
        bar.close()
    assert best_x is not None and best_cells is not None
    return _Search(best_x, best_f, best_cells, curve)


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


def check_out(out: Path) -> None:
    """Refuses an `out` that `write_outputs` could not write, before the search: not a
    .json name, it or its .csv / .png sibling a directory, or no writable directory to
    hold them (docs/harness.md, Guarantees)."""
    if out.suffix != ".json":
        raise HarnessError(f"--out must name a .json file, got {out}")
    for p in (out, out.with_suffix(".csv"), out.with_suffix(".png")):
        if p.is_dir():
            raise HarnessError(f"--out {out}: {p} is a directory")
    parent = out.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise HarnessError(f"--out {out}: {parent} is not a writable directory")


#: ``tune --out X.json``'s writer: X.json, X.csv and X.png, listed beside them (bench/output.py, Ownership).
OWNER = FilesOwner("tune", (".json", ".csv", ".png"), "parameters")


def write_outputs(result: TuneResult, out: Path) -> list[Path]:
    """The parameter JSON at `out`, the curve as CSV and PNG beside it (same stem).
    The caller holds ``locked(out, OWNER)``."""
    check_out(out)
    files: dict[str, str | bytes] = {
        ".json": json.dumps(result.document, indent=2, allow_nan=False) + "\n",
        ".csv": curve_csv(result.curve),
    }
    try:
        files[".png"] = curve_png(
            result.curve, f"CMA-ES, {result.document['family']} on {', '.join(result.document['scenarios'])}"
        )
    except ImportError:
        pass
    OWNER(out)
    OWNER.write(out, files)
    return [out.with_suffix(s) for s in files]
