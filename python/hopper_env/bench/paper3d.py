"""The 3-D experiments ``hopper-bench reproduce --3d`` runs into ``results/paper3d/``
(docs/environment3d.md, Baselines on the 3-D plant): every 3-D scenario under the
baselines of ``reproduce``, over seeds, and the planar special case beside its planar
twin."""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from hopper_env import _core
from hopper_env.bench.episode import RunResult
from hopper_env.bench.paper import REPRODUCE_POLICIES

#: The 3-D scenarios, in the order they are run and tabled.
SCENARIOS_3D = ("vertical_3d", "heading_30_3d", "turn_3d", "side_step_3d", "push_recovery_3d", "random_targets_3d")
#: The planar scenario each 3-D one reduces to, where it does (docs/environment3d.md,
#: Scenarios): the same episodes, so the same scores to integrator accuracy.
PLANAR_TWINS = {"vertical_3d": "vertical_seeded", "heading_30_3d": "lateral_050_seeded"}
#: The baselines, as ``reproduce`` runs them on the planar plant (the 2-D models read
#: the observation's commanded frame; the oracle searches the 3-D plant).
POLICIES_3D = REPRODUCE_POLICIES
#: Tolerances at which the twins are flown again (docs/model3d.md, Checks): the closed
#: loops amplify the integrator's error, and these show what is left without it.
TIGHT = {"method": "dop853", "rtol": 1e-11, "atol": 1e-13, "atol_fast": 1e-13}
#: The suffix of a twin's scenario name at `TIGHT` tolerances.
TIGHT_SUFFIX = "_tight"
#: Every scenario draws from its seed; five seeds per cell.
SEEDS_3D = tuple(range(5))
#: The files ``reproduce --3d`` writes beside summary.json and csv/.
FILES_3D = ("table3d.md", *(f"{s}.png" for s in SCENARIOS_3D))


def _tight(name: str) -> dict[str, Any]:
    """The built-in scenario `name` at `TIGHT` tolerances, named with `TIGHT_SUFFIX`."""
    sc: dict[str, Any] = json.loads(_core.builtin_scenario(name))
    sc["name"] = name + TIGHT_SUFFIX
    sc.setdefault("overrides", {})["integrator"] = dict(TIGHT)
    return sc


def jobs() -> list[tuple[str | dict[str, Any], str, int]]:
    """(scenario, policy, seed) of every run: the 3-D cells, the planar twins, then
    both sides of each twin pair at tight tolerances."""
    out: list[tuple[str | dict[str, Any], str, int]] = []
    out += [(sc, p, s) for sc in SCENARIOS_3D for p in POLICIES_3D for s in SEEDS_3D]
    out += [(tw, p, s) for tw in PLANAR_TWINS.values() for p in POLICIES_3D for s in SEEDS_3D]
    pairs = [name for pair in PLANAR_TWINS.items() for name in pair]
    out += [(_tight(n), p, s) for n in pairs for p in POLICIES_3D for s in SEEDS_3D]
    return out


def _cell(runs: Sequence[RunResult]) -> str:
    """Mean tracking score (cm) over the seeds, with the falls when there are any."""
    score = float(np.mean([r.metrics["tracking_score_cm"] for r in runs]))
    falls = sum(int(r.metrics["falls"]) for r in runs)
    return f"{score:.3f}" + (f" ({falls} of {len(runs)} fell)" if falls else "")


def table3d(results: Sequence[RunResult], meta: dict[str, Any]) -> str:
    """``table3d.md``: the tracking score of every baseline on every 3-D scenario, and
    the planar special case against its twin, from `results`."""
    by: dict[tuple[str, str], list[RunResult]] = {}
    for r in results:
        by.setdefault((r.scenario, r.policy), []).append(r)
    head = "| policy | " + " | ".join(f"`{s}`" for s in SCENARIOS_3D) + " |"
    lines = [
        "# Baselines on the 3-D plant",
        "",
        "Written by `hopper-bench reproduce --3d` "
        f"(hopper_env {meta['package_version']}, plant version {meta['plant_version']}); "
        "scenarios and reading in docs/environment3d.md.",
        "",
        f"Tracking score (cm: mean absolute apex error, a fall charging its lost hops; "
        f"docs/harness.md, Metrics), mean over seeds {SEEDS_3D[0]}-{SEEDS_3D[-1]}.",
        "",
        head,
        "|" + "---|" * (len(SCENARIOS_3D) + 1),
    ]
    for p in POLICIES_3D:
        lines.append(f"| `{p}` | " + " | ".join(_cell(by[(s, p)]) for s in SCENARIOS_3D) + " |")
    lines += ["", "## The planar special case, closed loop", ""]
    lines += [
        "Each twin is the 3-D scenario's planar reduction (`heading_30_3d` by the plant's "
        "invariance about the vertical as well), flown by the same baseline in closed loop at "
        "the default tolerances on both plants, same seeds. The largest apex-height difference "
        "over every hop of every seed:",
        "",
        "| policy | "
        + " | ".join(f"`{a}` / `{b}`, {t}" for a, b in PLANAR_TWINS.items() for t in ("default", "tight"))
        + " |",
        "|" + "---|" * (2 * len(PLANAR_TWINS) + 1),
    ]
    for p in POLICIES_3D:
        cells = []
        for s3, s2 in PLANAR_TWINS.items():
            for suffix in ("", TIGHT_SUFFIX):
                a = sorted(by[(s3 + suffix, p)], key=lambda r: r.seed)
                b = sorted(by[(s2 + suffix, p)], key=lambda r: r.seed)
                cells.append(_apex_gap(a, b))
        lines.append(f"| `{p}` | " + " | ".join(cells) + " |")
    lines += [
        "",
        f"`tight`: both plants at rtol {TIGHT['rtol']:g}, atol {TIGHT['atol']:g} (DOP853). Where a "
        "default-tolerance pair parts by more than the tight one, the closed loop has amplified "
        "the integrators' error: the two plants take different step sequences (the 3-D error norm "
        "runs over 19 components), and the 2-D models' loops on the lateral runs amplify such "
        "differences (results/perf/closed_loop_accuracy.md shows the same on the planar plant alone).",
    ]
    return "\n".join(lines) + "\n"


def _apex_gap(a: Sequence[RunResult], b: Sequence[RunResult]) -> str:
    """The largest apex-height difference (m) between paired runs over the hops both
    flew, and the falls where the two plants part."""
    gap = 0.0
    parted = 0
    for x, y in zip(a, b):
        if len(x.rows) != len(y.rows) or x.metrics["falls"] != y.metrics["falls"]:
            parted += 1
        for rx, ry in zip(x.rows, y.rows):
            if not rx["failure"] and not ry["failure"]:
                gap = max(gap, abs(rx["apex_height"] - ry["apex_height"]))
    return f"{gap:.1e} m" + (f" ({parted} runs end differently)" if parted else "")
