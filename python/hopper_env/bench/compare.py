"""Compare two runs cell by cell (scenario x seed) on the tracking score.

Used by ``hopper-bench score --baseline`` and ``hopper-bench compare`` (see
docs/ci.md, Comparing runs). A cell is worse when its tracking score rose by more
than ``tol_abs_cm + tol_rel * baseline``; a scenario is worse when any of its cells is,
or when, with at least `min_seeds(alpha)` seeds whose scores changed, a one-sided
paired Wilcoxon signed-rank test finds the scores higher at level `alpha` and their
mean rose by more than ``tol_abs_cm`` (a consistent rise too small to matter is not a
regression). The interval printed with each change is the range of the paired per-seed
differences: exact, and honest about how few seeds CI usually runs.
"""

from __future__ import annotations

import dataclasses
import json
import math
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hopper_env import safe_read, strict_json
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.escape import printable
from hopper_env.bench.extras import require
from hopper_env.bench.metrics import LOST_HOP_CAP_CM

#: Defaults of the tolerances and the test level.
TOL_ABS_CM = 0.05
TOL_REL = 0.05
ALPHA = 0.05
#: Fewest seeds with a changed score for which the paired test runs at all: the exact
#: one-sided test cannot reject with n seeds unless 2**-n < alpha, which needs 5 at the
#: default alpha 0.05 (2**-5 = 0.031); smaller alphas need more (`min_seeds`).
MIN_SEEDS_FOR_TEST = 5

METRIC = "tracking_score_cm"


def min_seeds(alpha: float) -> int:
    """Fewest non-zero paired differences for which the test runs at level `alpha`."""
    return max(MIN_SEEDS_FOR_TEST, math.floor(math.log2(1.0 / alpha)) + 1)


@dataclasses.dataclass
class Run:
    """Summary records of one run, read from a summary.json or a results directory."""

    label: str
    records: list[dict[str, Any]]


def load_run(path: str | Path) -> Run:
    """Records of `path`: a summary.json, a directory holding one, or a directory of
    run directories each holding one (their records concatenated)."""
    p = Path(path)
    if p.is_dir():
        files = [p / "summary.json"] if (p / "summary.json").is_file() else sorted(p.glob("*/summary.json"))
        if not files:
            raise HarnessError(f"'{path}' holds no summary.json (nor */summary.json)")
    elif p.is_file():
        files = [p]
    else:
        raise HarnessError(f"'{path}' is neither a summary.json nor a results directory")
    records: list[dict[str, Any]] = []
    for f in files:
        try:
            text = safe_read.read_text(f, "summary", safe_read.SUMMARY_BYTES_MAX)
        except ValueError as e:
            raise HarnessError(str(e)) from None
        try:
            data = strict_json.loads(text)
        except ValueError as e:
            raise HarnessError(f"cannot read '{f}': {e}") from None
        runs = data.get("runs") if isinstance(data, dict) else None
        if not isinstance(runs, list) or not all(isinstance(r, dict) for r in runs):
            raise HarnessError(f"'{f}' is not a hopper-bench summary (no 'runs' list)")
        for i, r in enumerate(runs):
            _check_record(r, f"'{f}' run {i}")
        records.extend(runs)
    if not records:
        raise HarnessError(f"'{path}' holds no runs")
    return Run(str(path), records)


def select_policy(run: Run, policy: str | None, flag: str) -> Run:
    """Only `policy`'s records; with None, the run must have one policy per scenario."""
    if policy is not None:
        recs = [r for r in run.records if r["policy"] == policy]
        if not recs:
            have = sorted({r["policy"] for r in run.records})
            raise HarnessError(f"{run.label} has no runs of policy '{policy}' ({flag}); it has: {', '.join(have)}")
        return Run(run.label, recs)
    by: dict[str, set[str]] = {}
    for r in run.records:
        by.setdefault(r["scenario"], set()).add(r["policy"])
    for sc, pols in by.items():
        if len(pols) > 1:
            raise HarnessError(
                f"{run.label} holds several policies on {sc} ({', '.join(sorted(pols))}); choose one with {flag}"
            )
    return run


@dataclasses.dataclass
class Cell:
    scenario: str
    seed: int
    baseline_policy: str
    current_policy: str
    baseline_cm: float
    current_cm: float
    allowed_cm: float
    baseline_hops_lost: int
    current_hops_lost: int

    @property
    def change_cm(self) -> float:
        return self.current_cm - self.baseline_cm

    @property
    def ok(self) -> bool:
        # A non-finite score (no scheduled hops) cannot be compared and never passes.
        return math.isfinite(self.change_cm) and self.change_cm <= self.allowed_cm

    def failure(self) -> str | None:
        if self.ok:
            return None
        return (
            f"tracking score {self.baseline_cm:.4f} -> {self.current_cm:.4f} cm "
            f"({self.change_cm:+.4f} cm, allowed +{self.allowed_cm:.4f} cm); "
            f"hops lost {self.baseline_hops_lost} -> {self.current_hops_lost}"
        )

    def to_json(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d.update(change_cm=self.change_cm, ok=self.ok)
        return d


@dataclasses.dataclass
class ScenarioComparison:
    scenario: str
    cells: list[Cell]
    alpha: float
    tol_abs_cm: float
    p_value: float | None
    test_note: str

    @property
    def changes(self) -> list[float]:
        return [c.change_cm for c in self.cells]

    @property
    def mean_change_cm(self) -> float:
        return sum(self.changes) / len(self.changes)

    @property
    def baseline_mean_cm(self) -> float:
        return sum(c.baseline_cm for c in self.cells) / len(self.cells)

    @property
    def current_mean_cm(self) -> float:
        return sum(c.current_cm for c in self.cells) / len(self.cells)

    @property
    def test_failed(self) -> bool:
        return self.p_value is not None and self.p_value < self.alpha and self.mean_change_cm > self.tol_abs_cm

    @property
    def failed_cells(self) -> list[Cell]:
        return [c for c in self.cells if not c.ok]

    @property
    def ok(self) -> bool:
        return not self.failed_cells and not self.test_failed

    def test_failure(self) -> str | None:
        if not self.test_failed:
            return None
        return (
            f"paired Wilcoxon signed-rank over {len(self.cells)} seeds: tracking score higher "
            f"(p = {self.p_value:.4g} < alpha {self.alpha}), mean change {self.mean_change_cm:+.4f} cm "
            f"> {self.tol_abs_cm} cm"
        )

    def line(self) -> str:
        ch = self.changes
        worse = len(self.failed_cells)
        p = "–" if self.p_value is None else f"{self.p_value:.3g}"
        return (
            f"{'PASS' if self.ok else 'FAIL'} {printable(self.scenario)}: "
            f"tracking score {self.baseline_mean_cm:.4f} -> "
            f"{self.current_mean_cm:.4f} cm, change {self.mean_change_cm:+.4f} cm "
            f"[per-seed range {min(ch):+.4f}, {max(ch):+.4f}] over {len(ch)} seeds; "
            f"{worse}/{len(ch)} cells worse beyond tolerance; Wilcoxon p {p} ({self.test_note})"
        )

    def to_json(self) -> dict[str, Any]:
        ch = self.changes
        return {
            "scenario": self.scenario,
            "seeds": [c.seed for c in self.cells],
            "baseline_mean_cm": self.baseline_mean_cm,
            "current_mean_cm": self.current_mean_cm,
            "mean_change_cm": self.mean_change_cm,
            "interval": {"kind": "range of paired per-seed differences", "low_cm": min(ch), "high_cm": max(ch)},
            "wilcoxon_p": self.p_value,
            "test": self.test_note,
            "cells_failed": len(self.failed_cells),
            "ok": self.ok,
        }


@dataclasses.dataclass
class Comparison:
    baseline: str
    current: str
    scenarios: list[ScenarioComparison]
    tol_abs_cm: float
    tol_rel: float
    alpha: float
    unpaired: list[str]

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.scenarios)

    @property
    def cells(self) -> list[Cell]:
        return [c for s in self.scenarios for c in s.cells]

    def summary_line(self) -> str:
        n_fail = sum(not s.ok for s in self.scenarios)
        pols = sorted({c.current_policy for c in self.cells})
        bpols = sorted({c.baseline_policy for c in self.cells})
        return (
            f"{'PASS' if self.ok else 'FAIL'}: {printable(', '.join(pols))} against baseline "
            f"{printable(self.baseline)} ({printable(', '.join(bpols))}): "
            f"{len(self.scenarios)} scenarios, {len(self.cells)} cells, "
            f"{n_fail} scenarios worse "
            f"(tolerance {self.tol_abs_cm} cm + {self.tol_rel:g} x baseline, alpha {self.alpha})"
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "metric": METRIC,
            "baseline": self.baseline,
            "current": self.current,
            "ok": self.ok,
            "settings": {
                "tol_abs_cm": self.tol_abs_cm,
                "tol_rel": self.tol_rel,
                "alpha": self.alpha,
                "min_seeds_for_test": min_seeds(self.alpha),
            },
            "scenarios": [s.to_json() for s in self.scenarios],
            "cells": [c.to_json() for c in self.cells],
            "unpaired": self.unpaired,
        }


def check_settings(tol_abs_cm: float, tol_rel: float, alpha: float) -> None:
    if not (math.isfinite(tol_abs_cm) and tol_abs_cm >= 0):
        raise HarnessError(f"--tol-abs-cm must be a non-negative number of cm, got {tol_abs_cm}")
    if not (math.isfinite(tol_rel) and tol_rel >= 0):
        raise HarnessError(f"--tol-rel must be a non-negative fraction (0.05 = 5 %), got {tol_rel}")
    if not (0 < alpha < 1):
        raise HarnessError(f"--alpha must be in (0, 1), got {alpha}")


def _check_record(r: dict[str, Any], where: str) -> None:
    """A summary record whose fields have the types and physically possible ranges the
    harness writes (docs/harness.md, Guarantees): a seed an integer in
    [0, 2^64 - 1], a tracking score null or a number in [0, LOST_HOP_CAP_CM] (each hop
    costs at most the cap), so that no baseline lets every controller pass."""
    for key in ("scenario", "scenario_hash", "policy", "seed", "metrics"):
        if key not in r:
            raise HarnessError(f"{where} has no '{key}'")
    for key in ("scenario", "scenario_hash", "policy"):
        if not isinstance(r[key], str):
            raise HarnessError(f"{where}: '{key}' must be a string, got {json.dumps(r[key])}")
    seed = r["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= 2**64 - 1:
        raise HarnessError(f"{where}: 'seed' must be an integer in [0, 2^64 - 1], got {json.dumps(seed)}")
    m = r["metrics"]
    if not isinstance(m, dict):
        raise HarnessError(f"{where}: 'metrics' must be an object")
    score = m.get(METRIC)
    if score is not None and (
        isinstance(score, bool) or not isinstance(score, (int, float)) or not 0 <= score <= LOST_HOP_CAP_CM
    ):
        raise HarnessError(
            f"{where}: '{METRIC}' must be null or a number of cm in [0, {LOST_HOP_CAP_CM:g}] "
            f"(no hop costs more than the lost-hop charge), got {json.dumps(score)}"
        )
    lost = m.get("hops_lost", 0)
    if isinstance(lost, bool) or not isinstance(lost, int) or lost < 0:
        raise HarnessError(f"{where}: 'hops_lost' must be a non-negative integer, got {json.dumps(lost)}")


def _key(r: dict[str, Any], by_policy: bool) -> tuple[str, str, int]:
    return (r["scenario"], r["policy"] if by_policy else "", int(r["seed"]))


def _index(run: Run, by_policy: bool) -> dict[tuple[str, str, int], dict[str, Any]]:
    out: dict[tuple[str, str, int], dict[str, Any]] = {}
    for r in run.records:
        k = _key(r, by_policy)
        if k in out:
            what = f"{k[0]} policy {k[1]} seed {k[2]}" if by_policy else f"{k[0]} seed {k[2]}"
            raise HarnessError(f"{run.label} holds {what} twice")
        out[k] = r
    return out


def _check_same_plant(b: dict[str, Any], c: dict[str, Any], base: Run, cur: Run) -> None:
    bp, cp = b.get("plant_version"), c.get("plant_version")
    if bp is None or cp is None:
        which = base.label if bp is None else cur.label
        raise HarnessError(
            f"{which} records no plant_version (written by an older hopper-bench); regenerate it to compare"
        )
    if bp != cp:
        raise HarnessError(
            f"plant version differs: baseline {base.label} has plant_version {bp}, "
            f"{cur.label} has {cp}; results of different plants are not comparable, regenerate the baseline"
        )
    if b["scenario_hash"] != c["scenario_hash"]:
        raise HarnessError(
            f"scenario '{b['scenario']}' differs: baseline {base.label} has scenario_hash {b['scenario_hash']}, "
            f"{cur.label} has {c['scenario_hash']}; regenerate the baseline or use the same scenario file"
        )


def _score(r: dict[str, Any], run: Run) -> float:
    m = r["metrics"]
    if METRIC not in m:
        raise HarnessError(f"{run.label} records no {METRIC} (written by an older hopper-bench); regenerate it")
    if m[METRIC] is None:
        # Written for a scenario that schedules no scored hop: there is nothing to compare.
        raise HarnessError(
            f"{run.label}: {r['scenario']} seed {r['seed']} has '{METRIC}' null (no hop scheduled after the "
            "skipped ones), which cannot be compared"
        )
    return float(m[METRIC])


def _wilcoxon(changes: Sequence[float], alpha: float) -> tuple[float | None, str]:
    nonzero = [d for d in changes if d != 0.0]
    need = min_seeds(alpha)
    if len(nonzero) < need:
        return None, f"skipped: {len(nonzero)} seeds changed, the test needs {need}"
    wilcoxon = require("the paired test over seeds needs scipy", "ci", "scipy.stats").wilcoxon
    with warnings.catch_warnings():
        # Ties and zeros switch scipy to the normal approximation with a warning.
        warnings.simplefilter("ignore")
        res = wilcoxon(nonzero, alternative="greater", zero_method="wilcox")
    return float(res.pvalue), f"one-sided, {len(nonzero)} seeds changed"


def compare_runs(
    base: Run,
    cur: Run,
    tol_abs_cm: float = TOL_ABS_CM,
    tol_rel: float = TOL_REL,
    alpha: float = ALPHA,
    require_all_current: bool = False,
) -> Comparison:
    """Pair the cells of `cur` with those of `base` and judge each scenario.

    Cells pair by scenario and seed; when either run holds several policies on a
    scenario, by scenario, policy and seed. With `require_all_current` every cell of
    `cur` must be in `base` (score --baseline); otherwise unpaired cells are listed."""
    check_settings(tol_abs_cm, tol_rel, alpha)

    def multi(run: Run) -> bool:
        seen: dict[str, str] = {}
        return any(seen.setdefault(r["scenario"], r["policy"]) != r["policy"] for r in run.records)

    by_policy = multi(base) or multi(cur)
    bi, ci = _index(base, by_policy), _index(cur, by_policy)
    missing = [k for k in ci if k not in bi]
    if require_all_current and missing:
        names = ", ".join(f"{k[0]} seed {k[2]}" for k in missing[:6]) + (" ..." if len(missing) > 6 else "")
        raise HarnessError(f"baseline {base.label} has no run for {names}; run the baseline's cells or regenerate it")
    paired = [k for k in ci if k in bi]
    if not paired:
        raise HarnessError(f"{base.label} and {cur.label} have no scenario x seed cell in common")
    unpaired = [
        f"{k[0]}{' ' + k[1] if k[1] else ''} seed {k[2]} only in {lab}"
        for lab, a, b in ((cur.label, ci, bi), (base.label, bi, ci))
        for k in a
        if k not in b
    ]
    groups: dict[str, list[Cell]] = {}
    for k in paired:
        b, c = bi[k], ci[k]
        _check_same_plant(b, c, base, cur)
        bs, cs = _score(b, base), _score(c, cur)
        name = f"{k[0]} [{k[1]}]" if by_policy else k[0]
        groups.setdefault(name, []).append(
            Cell(
                scenario=name,
                seed=k[2],
                baseline_policy=b["policy"],
                current_policy=c["policy"],
                baseline_cm=bs,
                current_cm=cs,
                allowed_cm=tol_abs_cm + tol_rel * abs(bs),
                baseline_hops_lost=int(b["metrics"].get("hops_lost", 0)),
                current_hops_lost=int(c["metrics"].get("hops_lost", 0)),
            )
        )
    scenarios = []
    for name, cells in groups.items():
        cells.sort(key=lambda c: c.seed)
        p, note = _wilcoxon([c.change_cm for c in cells], alpha)
        scenarios.append(ScenarioComparison(name, cells, alpha, tol_abs_cm, p, note))
    return Comparison(base.label, cur.label, scenarios, tol_abs_cm, tol_rel, alpha, unpaired)


def plan_score(base: Run, scenarios: Sequence[str] | None, seeds: Sequence[int] | None) -> list[tuple[str, int]]:
    """(scenario spec, seed) jobs of ``score --baseline``, checked before anything runs:
    the plant and every scenario's hash must equal the baseline's, and the baseline
    must hold every cell. Scenarios and seeds default to the baseline's."""
    from hopper_env import _core
    from hopper_env.scenarios import resolve_scenario

    for r in base.records:
        if r.get("plant_version") != _core.PLANT_VERSION:
            raise HarnessError(
                f"plant version differs: baseline {base.label} has plant_version {r.get('plant_version')}, "
                f"this hopper_env has {_core.PLANT_VERSION}; results of different plants are not comparable, "
                "regenerate the baseline"
            )
    names = list(dict.fromkeys(r["scenario"] for r in base.records))
    jobs: list[tuple[str, int]] = []
    for spec in scenarios if scenarios else names:
        name, text = resolve_scenario(spec)
        recs = [r for r in base.records if r["scenario"] == name]
        if not recs:
            raise HarnessError(f"baseline {base.label} has no runs of scenario '{name}'; it has: {', '.join(names)}")
        h = _core.scenario_hash(text)
        for r in recs:
            if r["scenario_hash"] != h:
                raise HarnessError(
                    f"scenario '{name}' differs: baseline {base.label} has scenario_hash {r['scenario_hash']}, "
                    f"'{spec}' here has {h}; regenerate the baseline or use the same scenario file"
                )
        have = sorted({int(r["seed"]) for r in recs})
        want = list(seeds) if seeds else have
        missing = [s for s in want if s not in have]
        if missing:
            raise HarnessError(
                f"baseline {base.label} has no run of {name} seed(s) {','.join(map(str, missing))}; "
                f"its seeds: {','.join(map(str, have))}"
            )
        jobs.extend((spec, s) for s in want)
    return jobs
