"""The readings tables of ``hopper-bench reproduce``: ``readings.md``, ``.json``, ``.csv``.

Table 1 puts the literal paper models beside each reading of their approximations and
the combinations (docs/baselines.md, Readings) on the paper's scenarios; table 2 puts a
few of them on the plant and profile readings of Table IV (``configs/lateral_0*_*.json``)
with the models told the plant. Every number is a metric of a run passed in.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from hopper_env.bench.engine import Job
from hopper_env.bench.episode import RunResult
from hopper_env.bench.paper import (
    PAPER_TABLE_IV,
    PLANT_READING_BASES,
    PLANT_READING_POLICIES,
    PLANT_READINGS,
    READING_ROWS,
    READING_SCENARIOS,
    TABLE_IV_CONTROLLERS,
)
from hopper_env.bench.reports import fmt

#: What the models' printed spring F = K_s / L leaves out of a plant reading, told the
#: plant or not (docs/baselines.md, Readings).
MODEL_GAPS = {
    "adiabatic": "a plant whose adiabatic spring the model's F = K_s / L does not represent",
    "gauge": "a plant whose back pressure the model's F = K_s / L does not represent",
}

#: Each change of a reading (``READING_ROWS``' parts) said in full (docs/baselines.md, Readings).
CHANGES = {
    "fixed point": "the coming touch-down height solved as a fixed point instead of taken from the previous hop",
    "measured apex": "the measured apex in place of the one the paper rebuilds from the previous lift-off",
}

#: The columns of ``readings.csv``, one line per (table, policy, scenario).
CSV_FIELDS = (
    "table",
    "policy",
    "changes",
    "scenario",
    "plant_reading",
    "model_knows_plant",
    "mean_abs_error_cm",
    "mean_rel_error_pct",
    "falls",
    "failure",
    "failure_hop",
    "hops_scored",
    "paper_abs_cm",
    "paper_rel_pct",
)

#: Table 1's scenarios, in column order.
SCENARIOS = tuple(name for name, _ in READING_SCENARIOS)

#: The plant-reading scenario of a lateral scenario and a reading; "nominal" is the base.
NOMINAL = "nominal"


def plant_scenario(base: str, reading: str) -> str:
    return base if reading == NOMINAL else f"{base}_{reading}"


def reading_jobs(policies: Sequence[str] = tuple(READING_ROWS), scenarios: Sequence[str] = SCENARIOS) -> list[Job]:
    """Table 1's episodes (seed 0), models nominal."""
    return [(sc, pol, 0) for sc in scenarios for pol in policies]


def plant_jobs(
    policies: Sequence[str] = PLANT_READING_POLICIES,
    readings: Sequence[str] = tuple(PLANT_READINGS),
    bases: Sequence[str] = PLANT_READING_BASES,
) -> list[Job]:
    """Table 2's episodes (seed 0), to be run with the models told the plant; the
    nominal column comes from table 1's runs (its plant is the nominal one)."""
    return [(plant_scenario(b, rd), pol, 0) for rd in readings for b in bases for pol in policies]


def _record(table: str, r: RunResult, plant_reading: str | None, knows: bool) -> dict[str, Any]:
    m = r.metrics
    paper = PAPER_TABLE_IV.get((r.policy, r.scenario)) if table == "readings" else None
    return {
        "table": table,
        "policy": r.policy,
        "changes": READING_ROWS.get(r.policy, ""),
        "scenario": r.scenario,
        "plant_reading": plant_reading,
        "model_knows_plant": knows,
        "mean_abs_error_cm": m["mean_abs_error_cm"],
        "mean_rel_error_pct": m["mean_rel_error_pct"],
        "falls": m["falls"],
        "failure": m["failure"],
        # The failure is on the episode's last hop.
        "failure_hop": m["hops"] if m["falls"] else None,
        "hops_scored": m["hops_scored"],
        "paper_abs_cm": paper[0] if paper else None,
        "paper_rel_pct": paper[1] if paper else None,
    }


def build(
    nominal: Sequence[RunResult],
    plant: Sequence[RunResult],
    rows: Sequence[str] = tuple(READING_ROWS),
    scenarios: Sequence[str] = SCENARIOS,
    plant_policies: Sequence[str] = PLANT_READING_POLICIES,
    readings: Sequence[str] = tuple(PLANT_READINGS),
    bases: Sequence[str] = PLANT_READING_BASES,
) -> dict[str, list[dict[str, Any]]]:
    """The two tables' records from the runs: `nominal` holds table 1's (models nominal),
    `plant` table 2's (models told the plant). A run a table needs and `nominal` /
    `plant` lacks is a KeyError naming it."""
    by_nom = {(r.policy, r.scenario): r for r in nominal}
    by_plant = {(r.policy, r.scenario): r for r in plant}

    def get(by: dict[tuple[str, str], RunResult], pol: str, sc: str) -> RunResult:
        try:
            return by[(pol, sc)]
        except KeyError:
            raise KeyError(f"readings table needs the run of {pol} on {sc}") from None

    t1 = [_record("readings", get(by_nom, pol, sc), None, False) for pol in rows for sc in scenarios]
    t2 = []
    for rd in (NOMINAL, *readings):
        for pol in plant_policies:
            for b in bases:
                sc = plant_scenario(b, rd)
                if rd == NOMINAL:
                    r = get(by_nom, pol, sc)
                    if r.model_plant:
                        raise ValueError(f"{sc} overrides the plant; it cannot be the nominal column")
                    t2.append(_record("plant_readings", r, rd, True))
                else:
                    t2.append(_record("plant_readings", get(by_plant, pol, sc), rd, True))
    return {"readings": t1, "plant_readings": t2}


def _cell(rec: dict[str, Any]) -> str:
    fell = f"{rec['failure']} at hop {rec['failure_hop']}" if rec["falls"] else "0"
    return f"{fmt(rec['mean_abs_error_cm'], 2)} | {fmt(rec['mean_rel_error_pct'], 2)} | {fell}"


def readings_md(tables: dict[str, list[dict[str, Any]]]) -> str:
    t1, t2 = tables["readings"], tables["plant_readings"]
    scen = list(dict.fromkeys(r["scenario"] for r in t1))
    out = [
        "# The paper's controllers under each reading",
        "",
        "Generated by `hopper-bench reproduce` (seed 0); every number is a metric of that",
        "run (`readings.json`, `readings.csv`, per-hop rows under `csv/`). Mean absolute",
        "apex error (cm) and mean relative error (%) over the scored hops (hops 6-150 on",
        "the lateral scenarios), and falls with the hop of the failure; a run that fell",
        "is scored over the hops before the fall. The paper's Table IV figure is beside",
        "where it has one. The readings are described in docs/baselines.md, Readings.",
        "",
        "## 1. Readings of the models' approximations (nominal plant, models nominal)",
        "",
        "| policy | changes | "
        + " | ".join(f"{s} abs (cm) | rel (%) | falls" for s in scen)
        + " | paper 050 / 045 (cm) |",
        "|---|---|" + "---|---|---|" * len(scen) + "---|",
    ]
    for pol in dict.fromkeys(r["policy"] for r in t1):
        recs = {r["scenario"]: r for r in t1 if r["policy"] == pol}
        papers = [recs[s]["paper_abs_cm"] for s in scen if s in recs and recs[s]["paper_abs_cm"] is not None]
        paper = " / ".join(f"{p:.2f}" for p in papers) if papers else "–"
        cells = " | ".join(_cell(recs[s]) for s in scen)
        out.append(f"| `{pol}` | {recs[scen[0]]['changes']} | {cells} | {paper} |")
    bases = list(dict.fromkeys(r["scenario"] for r in t2 if r["plant_reading"] == NOMINAL))
    out += [
        "",
        "## 2. Plant and profile readings (models told the plant)",
        "",
        "Each reading is a scenario file `configs/<scenario>_<reading>.json`; the models are",
        "told its plant (`--model-knows-plant`). The nominal rows are table 1's runs.",
        "",
        "| reading | policy | " + " | ".join(f"{b} abs (cm) | rel (%) | falls" for b in bases) + " |",
        "|---|---|" + "---|---|---|" * len(bases) + "",
    ]
    for rd in dict.fromkeys(r["plant_reading"] for r in t2):
        label = "nominal plant" if rd == NOMINAL else f"`{rd}`: {PLANT_READINGS.get(rd, rd)}"
        for pol in dict.fromkeys(r["policy"] for r in t2 if r["plant_reading"] == rd):
            row = [_cell(r) for r in t2 if r["plant_reading"] == rd and r["policy"] == pol]
            out.append(f"| {label} | `{pol}` | " + " | ".join(row) + " |")
    return "\n".join(out) + "\n"


def readings_json(tables: dict[str, list[dict[str, Any]]], provenance: dict[str, Any]) -> str:
    return json.dumps({**provenance, **tables}, indent=2, allow_nan=False) + "\n"


def readings_csv(tables: dict[str, list[dict[str, Any]]]) -> str:
    lines = [",".join(CSV_FIELDS)]
    for rec in tables["readings"] + tables["plant_readings"]:
        cells = []
        for f in CSV_FIELDS:
            v = rec[f]
            cells.append("" if v is None else repr(v) if isinstance(v, float) else str(v))
        lines.append(",".join(f'"{c}"' if "," in c else c for c in cells))
    return "\n".join(lines) + "\n"


def _find(recs: Sequence[dict[str, Any]], policy: str, scenario: str) -> dict[str, Any]:
    return next(r for r in recs if r["policy"] == policy and r["scenario"] == scenario)


def _pair(recs: Sequence[dict[str, Any]], policy: str, suffix: str = "") -> str:
    """`policy`'s mean abs errors on lateral_050 / lateral_045 (cm), with any failure."""
    parts = []
    for b in PLANT_READING_BASES:
        r = _find(recs, policy, b + suffix)
        fell = f" ({r['failure']} at hop {r['failure_hop']})" if r["falls"] else ""
        parts.append(f"{fmt(r['mean_abs_error_cm'], 2)}{fell}")
    return " / ".join(parts) + " cm"


def why_table_iv(tables: dict[str, list[dict[str, Any]]], maps: dict[str, Any]) -> str:
    """The section "Why our Table IV differs" of table_iv.md, every number from `tables`
    (``build``) and `maps`: policy -> its return map at 0.50 m and Table III's P_0,
    plus "crossing_kpa" (P_0 where the literal loop's dominant eigenvalue crosses -1)
    and "criterion_kpa" (P_0 of the analytic criterion), each None if not in range."""
    t1, t2 = tables["readings"], tables["plant_readings"]
    lit = maps["paper_1d"].eigenvalues
    fp = maps["paper_1d_fixed_point"].eigenvalues
    unstable = bool(min(e.real for e in lit) < -1)
    ev = ", ".join(f"{e.real:.3f}" for e in lit)
    cross, crit = maps.get("crossing_kpa"), maps.get("criterion_kpa")
    where = (
        f"; it becomes stable only above P_0 = {cross:.0f} kPa (the analytic criterion, a touch-down "
        f"spring force of 3.7 m_s g, gives {crit:.0f} kPa)"
        if cross is not None and crit is not None
        else ""
    )
    i_s = [r for r in t2 if r["plant_reading"] == "i_s_02"]
    i_s_worst = max((r["failure_hop"] for r in i_s if r["falls"]), default=None)
    i_s_fell = [r for r in i_s if r["falls"]]
    if i_s and len(i_s_fell) == len(i_s) and i_s_worst is not None:
        i_s_text = f"with I_s = 0.2 kg m² every one of them fails (the last at hop {i_s_worst})"
    elif i_s_fell:
        first = min(r["failure_hop"] for r in i_s_fell)
        i_s_text = f"with I_s = 0.2 kg m² {len(i_s_fell)} of its {len(i_s)} runs fail (the first at hop {first})"
    else:
        i_s_text = "I_s = 0.2 kg m² loses no run"
    one_d = ("paper_1d", "paper_1d_fixed_point", "paper_1d_measured_apex", "exact_td_1d")
    flown = [r for r in t1 + t2 if r["scenario"].startswith("lateral_050") and not r["falls"]]
    best = min((r for r in flown if r["policy"] in one_d), key=lambda r: r["mean_abs_error_cm"])
    best_lit = min((r for r in flown if r["policy"] == "paper_1d"), key=lambda r: r["mean_abs_error_cm"])
    paper_1d_050 = PAPER_TABLE_IV[("paper_1d", "lateral_050")][0]

    def plant_of(r: dict[str, Any]) -> str:
        return "the nominal plant" if r["plant_reading"] in (None, NOMINAL) else f"the {r['plant_reading']} reading"

    def unmodelled(r: dict[str, Any]) -> str:
        gap = MODEL_GAPS.get(r["plant_reading"] or "")
        return f", {gap}" if gap else ""

    def departures(pol: str) -> str:
        changes = READING_ROWS.get(pol, "")
        if not changes or pol in TABLE_IV_CONTROLLERS:
            return "the printed controller"
        parts = [CHANGES.get(c, c) for c in changes.split(" + ")]
        n = "once" if len(parts) == 1 else "twice" if len(parts) == 2 else f"{len(parts)} times"
        return f"which departs from the printed controller {n}: {'; '.join(parts)} (docs/baselines.md, Readings)"

    reach = "reaches" if best_lit["mean_abs_error_cm"] <= paper_1d_050 else "does not reach"
    lines = [
        "## Why our Table IV differs",
        "",
        "Every figure below is from this run (`readings.md`, `stability.md`; seed 0). Check it:",
        "`hopper-bench reproduce`, then read `results/paper/readings.md`.",
        "",
        f"1. **The literal 1-D loop is {'period-2 unstable' if unstable else 'stable'} in this plant.** "
        f"Its apex-to-apex return map (vertical hopping at 0.50 m, Table III's P_0 = 400 kPa) has "
        f"eigenvalues {ev}"
        + (", one below -1: the apex alternates instead of settling (`vertical.png`)" if unstable else "")
        + f"{where}. `paper_1d` scores {_pair(t1, 'paper_1d')} against the paper's 0.21 / 0.13 cm.",
        f"2. **Reading the touch-down height as a fixed point** (`paper_1d_fixed_point`, the previous "
        f"touch-down no longer fed back) gives eigenvalues {', '.join(f'{e.real:.3f}' for e in fp)} and "
        f"{_pair(t1, 'paper_1d_fixed_point')}; with the measured apex as well (`exact_td_1d`) "
        f"{_pair(t1, 'exact_td_1d')}; the measured apex alone (`paper_1d_measured_apex`) "
        f"{_pair(t1, 'paper_1d_measured_apex')}.",
        f"3. **The printed lift-off rate of the 2-D model reads two ways, both literal** (docs/baselines.md, "
        f"Angle convention): with theta from the ground behind the foot its vertical-speed term has the "
        f"wrong sign, `paper_2d_theta_behind` {_pair(t1, 'paper_2d_theta_behind')} against the paper's "
        f"0.62 / 0.40 cm; with theta from the ground ahead it is the exact rate, `paper_2d_theta_ahead` "
        f"{_pair(t1, 'paper_2d_theta_ahead')}; with the fixed point "
        f"{_pair(t1, 'paper_2d_theta_ahead_fixed_point')}; with the fixed point and the symmetric "
        f"lift-off angle (`paper_2d_theta_ahead_symmetric_lo_fixed_point`) "
        f"{_pair(t1, 'paper_2d_theta_ahead_symmetric_lo_fixed_point')}.",
        f"4. **The plant the paper leaves open moves the rest** (models told the plant): P_0 read as "
        f"gauge (501 kPa absolute, 101 kPa behind the piston) gives `paper_1d` {_pair(t2, 'paper_1d', '_gauge')}, "
        f"`paper_1d_fixed_point` "
        f"{_pair(t2, 'paper_1d_fixed_point', '_gauge')}, `exact_td_1d` {_pair(t2, 'exact_td_1d', '_gauge')}; "
        f"an adiabatic spring gives `paper_1d` {_pair(t2, 'paper_1d', '_adiabatic')}; {i_s_text}.",
        "",
        f"**Conclusion.** On lateral_050 the literal `paper_1d` {reach} the paper's {paper_1d_050:.2f} cm "
        f"under any reading measured here: its best is {fmt(best_lit['mean_abs_error_cm'], 2)} cm "
        f"({plant_of(best_lit)}); its loop is {'unstable' if unstable else 'stable'} at the printed pressure. "
        f"The best 1-D figure is {fmt(best['mean_abs_error_cm'], 2)} cm (`{best['policy']}` on "
        f"{plant_of(best)}{unmodelled(best)}), {departures(best['policy'])}. The paper's figures "
        "need a plant in which its printed loop is stable, or a controller other than the printed "
        "one; the paper does not say which.",
        "",
    ]
    return "\n".join(lines)
