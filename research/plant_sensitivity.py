"""The verdicts' sensitivity to the plant (issue 23, item 2): the paper's Table IV and
the leaderboard's ranking under each speed-loop variant, Table IV under each plant
reading, the rank correlation between the variants' rankings, every pair of
controllers whose order flips, and which conclusions of the paper's comparison
survive every variant.

- Speed-loop variants (control overrides on every scenario, docs/model.md, Foot
  placement): plant version 2's loop, version 3's, the plant's current defaults, and
  the decoupled loop (default k_v_att, no setting feedforward, k_ts_l = 0).
- Plant readings: the scenarios ``hopper-bench reproduce`` flies for table 2 of
  ``results/paper/readings.md`` (``configs/<lateral>_<reading>.json``, models told the
  plant), on the default speed loop.
- Table IV: each variant's lateral runs of seed 0 (the runs of ``reproduce``'s Table IV,
  which uses seed 0), for ``reproduce``'s policies and every reading of the models'
  approximations (``readings.md``'s rows).
- Ranking: the leaderboard's policies (``hopper-bench leaderboard``'s shipped set plus
  ``EXTRA_POLICIES``, the ones ``results/leaderboard/leaderboard.md`` was made with), its
  scenarios and seeds, scored and ranked by ``hopper_env.bench.leaderboard``.

    PYTHONPATH=python/examples python -m research.plant_sensitivity --out results/paper/plant_sensitivity

(``PYTHONPATH`` for ``EXTRA_POLICIES``, as for the leaderboard's command) writes
``<out>.md`` and ``<out>.json``; progress on stderr. Every number in them is a
metric of these runs. The whole leaderboard is flown under each variant (4 x 19
policies x 6 scenarios x 10 seeds, plus 150 reading runs): measured 5-8 min wall, 3.1-3.6
CPU-minutes, with ``--workers 2`` under ``nice -n 5`` on the 2-core machine shared at
load 4-5, so no subset of seeds is needed.
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from scipy import stats

from hopper_env.bench import leaderboard as lb
from hopper_env.bench.engine import Job, run_many
from hopper_env.bench.episode import RunResult
from hopper_env.bench.paper import (
    PAPER_TABLE_IV,
    PLANT_READING_BASES,
    PLANT_READINGS,
    READING_ROWS,
    REPRODUCE_POLICIES,
    TABLE_IV_SCENARIOS,
)
from hopper_env.bench.provenance import git_commit, versions
from hopper_env.bench.readings import plant_scenario
from hopper_env.bench.reports import fmt
from hopper_env.bench.seeds import seeds_text
from hopper_env.scenarios import load_scenario, merge_overrides

#: Policies the committed leaderboard adds to the shipped set (its command's
#: ``--policy``; importable with ``PYTHONPATH=python/examples``).
EXTRA_POLICIES = ("apex_feedback:ApexFeedback",)

#: The speed-loop variants: name -> (control overrides, what it is). None is the
#: plant's current defaults; "decoupled" keeps the default k_v_att.
VARIANTS: dict[str, tuple[dict[str, float] | None, str]] = {
    "version 2": ({"k_v_att": 10.0, "k_ts_l": 0.0}, "plant version 2's loop"),
    "version 3": ({"k_v_att": 20.0, "k_ts_l": 0.65}, "plant version 3's loop"),
    "default": (None, "the plant's current defaults"),
    "decoupled": ({"k_ts_l": 0.0}, "the default k_v_att, no setting feedforward"),
}
#: The variant the plant readings are flown on.
READINGS_ON = "default"
#: The control gains the variants change.
SPEED_GAINS = ("k_v_att", "k_ts_l")

#: The literal 1-D model and the two literal readings of the printed 2-D lift-off rate,
#: by angle convention (docs/baselines.md, Angle convention).
LITERAL_1D = "paper_1d"
LITERAL_2D = {
    "paper_2d_theta_behind": "the lift-off angle from the ground behind",
    "paper_2d_theta_ahead": "the lift-off angle from the ground ahead",
}

#: The conclusions checked under every variant: (better, worse, what it says, the
#: literal 2-D reading it concerns or None). "Better" is a lower tracking score (a fall
#: charges every hop it loses) on both Table IV scenarios.
CLAIMS: tuple[tuple[str, str, str, str | None], ...] = (
    (
        LITERAL_1D,
        "paper_2d_theta_behind",
        "the 1-D model beats the 2-D model (the paper's ranking)",
        "paper_2d_theta_behind",
    ),
    (
        LITERAL_1D,
        "paper_2d_theta_ahead",
        "the 1-D model beats the 2-D model (the paper's ranking)",
        "paper_2d_theta_ahead",
    ),
    (
        "paper_1d_fixed_point",
        "paper_2d_theta_ahead_fixed_point",
        "with the fixed point in both, the 1-D model beats the 2-D model",
        "paper_2d_theta_ahead",
    ),
    ("exact_td_1d", LITERAL_1D, "the improved 1-D reading beats the literal 1-D model", None),
    ("paper_1d_fixed_point", LITERAL_1D, "the fixed-point reading beats the literal 1-D model", None),
    (
        "paper_2d_theta_ahead_fixed_point",
        "paper_2d_theta_ahead",
        "the fixed point improves the 2-D model",
        "paper_2d_theta_ahead",
    ),
    (
        "exact_td_2d",
        "paper_2d_theta_behind",
        "the improved 2-D reading beats the literal 2-D model",
        "paper_2d_theta_behind",
    ),
)


def claim_policies() -> list[str]:
    """Every policy `CLAIMS` and `LITERAL_2D` name."""
    return list(dict.fromkeys([*LITERAL_2D, *(p for c in CLAIMS for p in c[:2])]))


def check_claims(table_policies: Sequence[str]) -> None:
    """Refuses a full run whose Table IV policies miss a policy a claim names (a
    baseline renamed): the claim would vanish from the report without a word."""
    missing = [p for p in claim_policies() if p not in table_policies]
    if missing:
        raise SystemExit(
            f"research/plant_sensitivity.py: CLAIMS names {', '.join(missing)}, not among the Table IV "
            "policies (renamed baselines?); update CLAIMS and LITERAL_2D"
        )


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# --- Rankings ---------------------------------------------------------------------------


def kendall_tau(a: Sequence[str], b: Sequence[str]) -> float:
    """Kendall's tau (scipy) between two rankings of the same policies, best first."""
    if sorted(a) != sorted(b) or len(set(a)) != len(a):
        raise ValueError("the rankings must order the same distinct policies")
    pos = {p: i for i, p in enumerate(b)}
    return float(stats.kendalltau(range(len(a)), [pos[p] for p in a]).statistic)


def flips(a: Sequence[str], b: Sequence[str]) -> list[tuple[str, str]]:
    """The pairs (p, q) that ranking `a` puts p before q and `b` after (best first),
    in `a`'s order."""
    pos = {p: i for i, p in enumerate(b)}
    return [(p, q) for p, q in itertools.combinations(a, 2) if pos[p] > pos[q]]


def flip_table(rankings: Mapping[str, Sequence[str]]) -> list[tuple[str, str]]:
    """Every pair of policies whose order differs between any two of `rankings`, each
    once, ordered as the first ranking has it."""
    names = list(rankings)
    first = rankings[names[0]]
    pos = {v: {p: i for i, p in enumerate(r)} for v, r in rankings.items()}
    out = []
    for p, q in itertools.combinations(first, 2):
        orders = {pos[v][p] < pos[v][q] for v in names}
        if len(orders) > 1:
            out.append((p, q))
    return out


# --- Runs -------------------------------------------------------------------------------


def variant_scenario(scenario: str | Mapping[str, Any], control: Mapping[str, float] | None) -> dict[str, Any]:
    """`scenario` (a name, path or dict) with the variant's control overrides merged in."""
    sc = load_scenario(scenario)
    return merge_overrides(sc, {"control": dict(control)}) if control else sc


def default_gains() -> dict[str, float]:
    """The plant's current default values of `SPEED_GAINS`, from the core's config."""
    from hopper_env import _core
    from hopper_env.scenarios import scenario_json

    control = json.loads(_core.Env(scenario_json("vertical_short")).config_json())["control"]
    return {k: float(control[k]) for k in SPEED_GAINS}


def table_iv_policies() -> list[str]:
    """``reproduce``'s Table IV policies, then every reading of ``readings.md``."""
    return list(dict.fromkeys([*REPRODUCE_POLICIES, *READING_ROWS]))


def leaderboard_policies() -> list[str]:
    return list(dict.fromkeys([*lb.shipped_policies(Path(".")), *EXTRA_POLICIES]))


def run_all(
    policies: Sequence[str],
    scenarios: Sequence[str | Mapping[str, Any]],
    seeds: Sequence[int],
    variants: Mapping[str, tuple[dict[str, float] | None, str]],
    table_policies: Sequence[str],
    readings: Sequence[str],
    bases: Sequence[str],
    workers: int | None,
    progress: bool = True,
) -> dict[str, Any]:
    """The runs: per variant, `policies` x `scenarios` x `seeds` (nominal models); per
    plant reading, `table_policies` on each of `bases` (models told the plant, seed 0)."""
    by_variant: dict[str, list[RunResult]] = {}
    for v, (control, _) in variants.items():
        log(f"variant {v}: {len(policies)} policies x {len(scenarios)} scenarios x {len(seeds)} seeds")
        jobs: list[Job] = [
            (variant_scenario(sc, control), pol, seed) for pol in policies for sc in scenarios for seed in seeds
        ]
        extra = [p for p in table_policies if p not in policies]
        jobs += [(variant_scenario(b, control), pol, 0) for pol in extra for b in bases]
        by_variant[v] = run_many(jobs, workers=workers, progress=progress)
    by_reading: dict[str, list[RunResult]] = {}
    for rd in readings:
        log(f"plant reading {rd}")
        jobs = [(plant_scenario(b, rd), pol, 0) for pol in table_policies for b in bases]
        by_reading[rd] = run_many(jobs, workers=workers, progress=progress, model_knows_plant=True)
    return {"variants": by_variant, "readings": by_reading}


# --- Tables -----------------------------------------------------------------------------


def _cell(r: RunResult) -> dict[str, Any]:
    m = r.metrics
    return {
        "mean_abs_error_cm": m["mean_abs_error_cm"],
        "tracking_score_cm": m["tracking_score_cm"],
        "falls": m["falls"],
        "failure": m["failure"] or None,
        "failure_hop": m["hops"] if m["falls"] else None,
    }


def table_iv_cells(
    runs: Sequence[RunResult], policies: Sequence[str], bases: Sequence[str], suffix: str = ""
) -> dict[str, dict[str, dict[str, Any]]]:
    """policy -> base scenario -> seed 0's Table IV figures (the run of `base + suffix`)."""
    by = {(r.policy, r.scenario): r for r in runs if r.seed == 0}
    return {
        pol: {b: _cell(by[(pol, b + suffix)]) for b in bases if (pol, b + suffix) in by}
        for pol in policies
        if any((pol, b + suffix) in by for b in bases)
    }


def build(
    runs: Mapping[str, Any], scenarios: Sequence[str], table_policies: Sequence[str], bases: Sequence[str]
) -> dict[str, Any]:
    """Every figure of the report from the runs of ``run_all``."""
    columns: dict[str, dict[str, dict[str, dict[str, Any]]]] = {}
    rankings: dict[str, list[dict[str, Any]]] = {}
    for v, rs in runs["variants"].items():
        columns[v] = table_iv_cells(rs, table_policies, bases)
        board = [r for r in rs if r.scenario in scenarios]
        rankings[v] = lb.ranking(lb.cells(board), scenarios)
    for rd, rs in runs["readings"].items():
        columns[rd] = table_iv_cells(rs, table_policies, bases, f"_{rd}")
    order = {v: [r["policy"] for r in rk] for v, rk in rankings.items()}
    taus = [
        {"a": a, "b": b, "tau": kendall_tau(order[a], order[b]), "flips": len(flips(order[a], order[b]))}
        for a, b in itertools.combinations(order, 2)
    ]
    overall = {v: {r["policy"]: r["overall_score_cm"] for r in rk} for v, rk in rankings.items()}
    flipped = (
        [
            {
                "pair": [p, q],
                "ahead": {v: p if order[v].index(p) < order[v].index(q) else q for v in order},
                "overall_cm": {v: [overall[v][p], overall[v][q]] for v in order},
            }
            for p, q in flip_table(order)
        ]
        if order
        else []
    )
    return {
        "table_iv": columns,
        "rankings": rankings,
        "kendall_tau": taus,
        "flips": flipped,
        "claims": claims(columns, bases),
    }


def _score(cells: Mapping[str, Mapping[str, Any]], pol: str, bases: Sequence[str]) -> list[float] | None:
    if pol not in cells or any(b not in cells[pol] for b in bases):
        return None
    return [cells[pol][b]["tracking_score_cm"] for b in bases]


def verdict(better: Sequence[float], worse: Sequence[float]) -> str:
    """ "holds" when every score of `better` is below `worse`'s, "reversed" when none is,
    else "split"."""
    wins = [x < y for x, y in zip(better, worse)]
    return "holds" if all(wins) else "reversed" if not any(wins) else "split"


def claims(columns: Mapping[str, Mapping[str, Any]], bases: Sequence[str]) -> list[dict[str, Any]]:
    """Each claim of `CLAIMS` under every column (variant or reading) that ran both
    policies: its ``verdict`` on the tracking scores over `bases`."""
    out = []
    for better, worse, text, reading in CLAIMS:
        per = {}
        for col, cells in columns.items():
            sb, sw = _score(cells, better, bases), _score(cells, worse, bases)
            if sb is None or sw is None:
                continue
            per[col] = {"better_cm": sb, "worse_cm": sw, "verdict": verdict(sb, sw)}
        if per:
            label = f"{text}, the 2-D rate read with {LITERAL_2D[reading]} (`{reading}`)" if reading else text
            out.append({"better": better, "worse": worse, "claim": label, "columns": per})
    return out


# --- Markdown ---------------------------------------------------------------------------


def _fig(c: Mapping[str, Any] | None) -> str:
    if c is None:
        return "–"
    fell = f" ({c['failure']} at hop {c['failure_hop']})" if c["falls"] else ""
    return f"{fmt(c['mean_abs_error_cm'], 2)}{fell}"


def _pairs(xs: Sequence[float]) -> str:
    return " / ".join(fmt(x, 2) for x in xs)


def claims_table(cl: Sequence[Mapping[str, Any]]) -> list[str]:
    """One row per claim, one column per variant or reading: the verdict and both
    policies' tracking scores."""
    cols = list(dict.fromkeys(col for c in cl for col in c["columns"]))
    lines = ["| claim | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    for c in cl:
        cells = []
        for col in cols:
            x = c["columns"].get(col)
            cells.append("–" if x is None else f"{x['verdict']}: {_pairs(x['better_cm'])} vs {_pairs(x['worse_cm'])}")
        lines.append(f"| {c['claim']}: `{c['better']}` vs `{c['worse']}` | " + " | ".join(cells) + " |")
    return lines


def paragraph(cl: Sequence[Mapping[str, Any]]) -> list[str]:
    """Which conclusions survive every column and which do not (the figures are in
    ``claims_table``)."""
    keep = [c for c in cl if all(x["verdict"] == "holds" for x in c["columns"].values())]
    lose = [c for c in cl if c not in keep]
    lines = []
    if keep:
        lines.append(
            "**Survive every variant and reading:** "
            + "; ".join(f"{c['claim']} (`{c['better']}` against `{c['worse']}`)" for c in keep)
            + "."
        )
    else:
        lines.append("**No conclusion checked here survives every variant and reading.**")
    lines.append("")
    if lose:
        parts = []
        for c in lose:
            by = {v: [col for col, x in c["columns"].items() if x["verdict"] == v] for v in ("reversed", "split")}
            holds = [col for col, x in c["columns"].items() if x["verdict"] == "holds"]
            said = [f"reversed under {', '.join(by['reversed'])}" if by["reversed"] else ""]
            said.append(f"split under {', '.join(by['split'])}" if by["split"] else "")
            said.append(f"holds under {', '.join(holds)}" if holds else "holds under none")
            parts.append(f"{c['claim']} (`{c['better']}` against `{c['worse']}`): " + "; ".join(x for x in said if x))
        lines.append("**Do not survive every variant and reading:**")
        lines.append("")
        lines += [f"- {p}." for p in parts]
    else:
        lines.append("**Every conclusion checked here survives every variant and reading.**")
    return lines


def markdown(doc: Mapping[str, Any]) -> str:
    res = doc["results"]
    bases = doc["bases"]
    cols = list(res["table_iv"])
    gains = doc["default_gains"]
    out = [
        "# The verdicts' sensitivity to the plant",
        "",
        f"Generated by `{doc['command']}` (research/plant_sensitivity.py; issue 23, item 2). "
        f"hopper_env {doc['versions']['hopper_env']}, plant version {doc['versions']['plant_version']}, "
        f"commit {doc['git_commit'] or 'unknown'}; numpy {doc['versions'].get('numpy')}, "
        f"scipy {doc['versions'].get('scipy')}. Every number below is a metric of these runs.",
        "",
        "## Variants",
        "",
        "| variant | control overrides | what it is |",
        "|---|---|---|",
    ]
    for v, spec in doc["variants"].items():
        ov = ", ".join(f"{k} = {val:g}" for k, val in spec["control"].items()) if spec["control"] else "none"
        out.append(f"| {v} | {ov} | {spec['what']} |")
    out += [
        "",
        "The plant's current defaults: "
        + ", ".join(f"{k} = {val:g}" for k, val in gains.items())
        + " (docs/model.md, Foot placement).",
    ]
    if doc["readings"]:
        out += [
            f"Plant readings (on the {READINGS_ON} speed loop, models told the plant, as in table 2 of "
            "`readings.md`): " + "; ".join(f"`{rd}`: {PLANT_READINGS.get(rd, rd)}" for rd in doc["readings"]) + ".",
        ]
    out += [
        "",
        "## Table IV under each variant",
        "",
        "Mean absolute apex error (cm) over the scored hops of seed 0, as in `table_iv.md`; a run",
        "that fell is scored over the hops before the fall and marked. Paper: Table IV.",
        "",
        "| controller | desired apex (m) | paper | " + " | ".join(cols) + " |",
        "|---|---|---|" + "---|" * len(cols),
    ]
    height = dict(TABLE_IV_SCENARIOS)
    for pol in doc["table_policies"]:
        for b in bases:
            row = [_fig(res["table_iv"][c].get(pol, {}).get(b)) for c in cols]
            if all(x == "–" for x in row):
                continue
            paper = PAPER_TABLE_IV.get((pol, b))
            y = height.get(b)
            out.append(
                f"| `{pol}` | {'–' if y is None else f'{y:.2f}'} | {f'{paper[0]:.2f}' if paper else '–'} | "
                + " | ".join(row)
                + " |"
            )
    ranks = res["rankings"]
    vs = list(ranks)
    out += [
        "",
        "## The leaderboard's ranking under each speed-loop variant",
        "",
        f"Scenarios {', '.join(doc['scenarios'])}; seeds {seeds_text(doc['seeds'])}; ranked by the mean "
        "of the cell scores (tracking score, cm), as `hopper-bench leaderboard` ranks "
        "(results/leaderboard/leaderboard.md). Each cell: rank (overall score); rows in the order of the "
        f"{READINGS_ON} variant's ranking.",
        "",
        "| policy | " + " | ".join(vs) + " |",
        "|---|" + "---|" * len(vs),
    ]
    pos = {v: {r["policy"]: r for r in rk} for v, rk in ranks.items()}
    for r in ranks[READINGS_ON if READINGS_ON in ranks else vs[0]] if vs else []:
        p = r["policy"]
        out.append(
            f"| `{lb._label(p)}` | "
            + " | ".join(f"{pos[v][p]['rank']} ({fmt(pos[v][p]['overall_score_cm'])})" for v in vs)
            + " |"
        )
    out += [
        "",
        "## Rank correlation",
        "",
        "Kendall's tau (scipy.stats.kendalltau) between the rankings of each pair of variants,",
        "with the number of pairs of policies whose order differs.",
        "",
        "| variant | variant | Kendall tau | pairs flipped |",
        "|---|---|---:|---:|",
    ]
    for t in res["kendall_tau"]:
        out.append(f"| {t['a']} | {t['b']} | {t['tau']:.3f} | {t['flips']} |")
    out += [
        "",
        "## Pairs whose order flips",
        "",
        "Every pair of policies whose order differs between any two variants: which is ahead",
        "under each, with both overall scores (cm).",
        "",
    ]
    if res["flips"]:
        out += ["| pair | " + " | ".join(vs) + " |", "|---|" + "---|" * len(vs)]
        for f in res["flips"]:
            p, q = f["pair"]
            cells = [
                f"`{lb._label(f['ahead'][v])}` ({fmt(f['overall_cm'][v][0])} / {fmt(f['overall_cm'][v][1])})"
                for v in vs
            ]
            out.append(f"| `{lb._label(p)}` / `{lb._label(q)}` | " + " | ".join(cells) + " |")
    else:
        out.append("No pair flips: every variant ranks the policies alike.")
    out += [
        "",
        "## Which conclusions survive",
        "",
        "Each conclusion of the paper's comparison, checked under every variant and plant reading "
        f"on {' and '.join(bases)} (seed 0): it holds where the first policy's tracking score is "
        "lower on each of them, is reversed where it is lower on none, and is split otherwise (a fall "
        "charges 100 cm for every hop it loses). Cells: the verdict, then both policies' tracking "
        f"scores (cm) on {' / '.join(bases)}.",
        "",
        *claims_table(res["claims"]),
        "",
        *paragraph(res["claims"]),
        "",
    ]
    return "\n".join(out)


def report(
    out: Path,
    command: str,
    policies: Sequence[str],
    scenarios: Sequence[str | Mapping[str, Any]],
    seeds: Sequence[int],
    variants: Mapping[str, tuple[dict[str, float] | None, str]] = VARIANTS,
    table_policies: Sequence[str] | None = None,
    readings: Sequence[str] = tuple(PLANT_READINGS),
    bases: Sequence[str] = PLANT_READING_BASES,
    workers: int | None = 2,
    progress: bool = True,
) -> dict[str, Any]:
    """Runs everything and writes ``<out>.md`` and ``<out>.json``; returns the document."""
    table_policies = list(table_policies if table_policies is not None else table_iv_policies())
    names = [load_scenario(s)["name"] for s in scenarios]
    runs = run_all(policies, scenarios, seeds, variants, table_policies, readings, bases, workers, progress)
    doc = {
        "format": "hopper_env.plant_sensitivity/1",
        "command": command,
        "versions": versions("numpy", "scipy", "gymnasium"),
        "git_commit": git_commit(),
        "default_gains": default_gains(),
        "variants": {v: {"control": c or {}, "what": w} for v, (c, w) in variants.items()},
        "readings": list(readings),
        "readings_on": READINGS_ON,
        "policies": list(policies),
        "table_policies": table_policies,
        "scenarios": names,
        "bases": list(bases),
        "seeds": list(seeds),
        "results": build(runs, names, table_policies, bases),
    }
    from hopper_env.bench.output import strict_json

    out.parent.mkdir(parents=True, exist_ok=True)
    Path(f"{out}.json").write_text(json.dumps(strict_json(doc), indent=2, allow_nan=False) + "\n")
    Path(f"{out}.md").write_text(markdown(doc))
    return doc


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="path stem: writes <out>.md and <out>.json")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    a = ap.parse_args(argv)
    missing = [p for p in EXTRA_POLICIES if importlib.util.find_spec(p.partition(":")[0]) is None]
    if missing:
        print(f"cannot import {', '.join(missing)}: run with PYTHONPATH=python/examples", file=sys.stderr)
        return 2
    check_claims(table_iv_policies())
    cmd = "PYTHONPATH=python/examples python -m research.plant_sensitivity --out " + a.out
    cmd += f" --workers {a.workers}" if a.workers != 2 else ""
    report(
        Path(a.out),
        cmd,
        leaderboard_policies(),
        # Protocol 1's scenarios, those of the committed plant_sensitivity.md: without a
        # seeded drop height, on which every variant's ranking was measured.
        lb.SCENARIOS_V1,
        lb.DEFAULT_SEEDS,
        workers=a.workers,
        progress=not a.quiet,
    )
    print(f"wrote {a.out}.md, {a.out}.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
