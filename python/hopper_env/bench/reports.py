"""Reports of results, for people and for CI systems (docs/ci.md, Reports).

For people: markdown tables of all runs and of Table IV beside the paper's. For CI
systems, read without custom code: JUnit XML, JSON, GitHub Actions annotations and job
summary, markdown and a PNG of a score or a comparison.

The CI reports are built from `Case`s: one per scenario x seed (and one per scenario for
the paired test over seeds when it ran), each with the failure texts of every gate it
failed (the fixed limit and the baseline, when score runs both).
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hopper_env.bench.compare import Comparison
from hopper_env.bench.episode import RunResult
from hopper_env.bench.escape import printable, workflow_data, workflow_property
from hopper_env.bench.output import atomic_write
from hopper_env.bench.paper import PAPER_TABLE_IV, TABLE_IV_CONTROLLERS, TABLE_IV_SCENARIOS

# --- Tables for people ---------------------------------------------------------------


def fmt(v: Any, nd: int = 3) -> str:
    """A number with `nd` decimals, or a dash for a missing or non-finite one."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{v:.{nd}f}"


def _falls(m: dict[str, Any]) -> str:
    return f"{m['falls']}{' (' + m['failure'] + ' at hop ' + str(m['hops']) + ')' if m['failure'] else ''}"


def metrics_table(results: Sequence[RunResult]) -> str:
    head = (
        "| scenario | policy | seed | tracking score (cm) | mean abs (cm) | mean rel (%) | RMS (cm) | max (cm) "
        "| speed err (m/s) | falls | hops lost | clipped actions | settle hops |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in results:
        m = r.metrics
        settle = ",".join("–" if s is None else str(s) for s in m["settle_hops"]) or "–"
        lines.append(
            f"| {r.scenario} | {r.policy} | {r.seed} | {fmt(m.get('tracking_score_cm'))} "
            f"| {fmt(m['mean_abs_error_cm'])} "
            f"| {fmt(m['mean_rel_error_pct'])} | {fmt(m['rms_error_cm'])} "
            f"| {fmt(m['max_abs_error_cm'])} | {fmt(m['mean_abs_speed_error_mps'])} "
            f"| {_falls(m)} | {m.get('hops_lost', '–')} | {m.get('clipped_actions', '–')} | {settle} |"
        )
    return head + "\n".join(lines) + "\n"


def table_iv(results: Sequence[RunResult]) -> str:
    by = {(r.policy, r.scenario): r.metrics for r in results}
    out = [
        "# Table IV reproduced",
        "",
        "Average absolute and relative apex-height error in the lateral runs (target speed",
        "ramped 0 to 1.0 m/s over 120 hops, then held 30). Same definitions as the paper:",
        "mean over the scored hops of |y_max - y_d| and of |y_max - y_d| / y_d; the first",
        "`skip_hops` hops of each scenario (the drop transient) are not scored. A run that",
        "fell is scored over the hops before the fall and marked.",
        "",
        "| controller | desired apex (m) | paper abs (cm) | paper rel (%) | ours abs (cm) | ours rel (%) | falls |",
        "|---|---|---|---|---|---|---|",
    ]
    listed = list(TABLE_IV_CONTROLLERS)
    policies = listed + sorted({r.policy for r in results} - set(listed))
    for pol in policies:
        for sc, y in TABLE_IV_SCENARIOS:
            m = by.get((pol, sc))
            if m is None:
                continue
            paper = PAPER_TABLE_IV.get((pol, sc))
            pa, pr = (f"{paper[0]:.2f}", f"{paper[1]:.2f}") if paper else ("–", "–")
            fell = f"{m['falls']} ({m['failure']} at hop {m['hops']})" if m["falls"] else "0"
            out.append(
                f"| {TABLE_IV_CONTROLLERS.get(pol, pol)} | {y:.2f} | {pa} | {pr} "
                f"| {fmt(m['mean_abs_error_cm'], 2)} | {fmt(m['mean_rel_error_pct'], 2)} | {fell} |"
            )
    out += ["", "## All runs", "", metrics_table(results)]
    return "\n".join(out)


# --- Reports of a score or a comparison ------------------------------------------------


@dataclasses.dataclass
class Case:
    """One JUnit testcase: a scenario x seed cell, or a scenario's paired test."""

    scenario: str
    name: str
    failures: list[str]
    details: str

    @property
    def ok(self) -> bool:
        return not self.failures


def merge_cases(cases: Sequence[Case]) -> list[Case]:
    """One case per scenario and name, in first-seen order, with all their failures."""
    out: dict[tuple[str, str], Case] = {}
    for c in cases:
        k = (c.scenario, c.name)
        if k in out:
            m = out[k]
            out[k] = Case(c.scenario, c.name, m.failures + c.failures, m.details + "\n" + c.details)
        else:
            out[k] = Case(c.scenario, c.name, list(c.failures), c.details)
    return list(out.values())


def policy_label(record: Mapping[str, Any]) -> str:
    """A summary record's policy, marked when it read the simulator (the privileged track)."""
    from hopper_env.bench.episode import PRIVILEGED_MARK

    return f"{record['policy']} ({PRIVILEGED_MARK})" if record.get("privileged") else str(record["policy"])


def threshold_cases(records: Sequence[dict[str, Any]], limit_cm: float) -> list[Case]:
    """Cases of the fixed gate: mean absolute error within `limit_cm` and no fall."""
    out = []
    for r in records:
        m = r["metrics"]
        # None: nothing scored, the policy having fallen inside the skipped hops.
        err = m["mean_abs_error_cm"]
        fails = []
        if err is None:
            fails.append(f"no hop scored: {m.get('not_scored', 'fell before the scored hops')}")
        elif not (math.isfinite(err) and err <= limit_cm):
            fails.append(f"mean abs error {err:.4f} cm exceeds the limit {limit_cm} cm")
        if m["falls"]:
            fails.append(f"fell ({m['failure']}) at hop {m['hops']}, {m.get('hops_lost', '?')} scored hops lost")
        out.append(
            Case(
                r["scenario"],
                f"seed {r['seed']}",
                fails,
                f"{policy_label(r)} on {r['scenario']} seed {r['seed']}: mean abs error {fmt(err, 4)} cm, "
                f"tracking score {fmt(m.get('tracking_score_cm'), 4)} cm, falls {m['falls']}",
            )
        )
    return out


def comparison_cases(comp: Comparison) -> list[Case]:
    out = []
    for s in comp.scenarios:
        for c in s.cells:
            f = c.failure()
            out.append(
                Case(
                    s.scenario,
                    f"seed {c.seed}",
                    [f] if f else [],
                    f"{c.current_policy} against {c.baseline_policy}: tracking score {c.baseline_cm:.4f} -> "
                    f"{c.current_cm:.4f} cm ({c.change_cm:+.4f} cm, allowed +{c.allowed_cm:.4f} cm)",
                )
            )
        if s.p_value is not None:
            f = s.test_failure()
            out.append(Case(s.scenario, f"paired Wilcoxon over {len(s.cells)} seeds", [f] if f else [], s.line()))
    return out


#: Characters XML 1.0 cannot hold, even escaped: C0 controls but tab, LF and CR, lone
#: surrogates (a name's bytes that are not UTF-8, which no UTF-8 file can hold either).
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _xml_text(s: str) -> str:
    """`s` with each character XML cannot hold written as ``\\xNN`` or ``\\uNNNN`` (a
    policy's name or message may hold any; docs/harness.md, Guarantees)."""
    return _NOT_XML.sub(lambda m: repr(m.group())[1:-1], s)


def junit_xml(cases: Sequence[Case], suite: str = "hopper-bench") -> str:
    """JUnit XML: one <testsuite> per scenario, one <testcase> per case, a <failure>
    per failed case carrying the numbers; every text escaped to well-formed XML."""
    cases = [
        dataclasses.replace(
            c,
            scenario=_xml_text(c.scenario),
            name=_xml_text(c.name),
            failures=[_xml_text(f) for f in c.failures],
            details=_xml_text(c.details),
        )
        for c in cases
    ]
    suite = _xml_text(suite)
    root = ET.Element(
        "testsuites",
        name=suite,
        tests=str(len(cases)),
        failures=str(sum(not c.ok for c in cases)),
        errors="0",
        skipped="0",
    )
    by: dict[str, list[Case]] = {}
    for c in cases:
        by.setdefault(c.scenario, []).append(c)
    for sc, cs in by.items():
        ts = ET.SubElement(
            root,
            "testsuite",
            name=f"{suite}.{sc}",
            tests=str(len(cs)),
            failures=str(sum(not c.ok for c in cs)),
            errors="0",
            skipped="0",
            time="0",
        )
        for c in cs:
            tc = ET.SubElement(ts, "testcase", classname=f"{suite}.{sc}", name=c.name, time="0")
            if c.failures:
                fe = ET.SubElement(tc, "failure", message=c.failures[0], type="regression")
                fe.text = "\n".join(c.failures)
            ET.SubElement(tc, "system-out").text = c.details
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def github_annotations(cases: Sequence[Case], lines: Sequence[str]) -> str:
    """`::error` per failed case, `::notice` per result line (GitHub Actions workflow
    commands, escaped as the runner expects)."""
    out = []
    for c in cases:
        for f in c.failures:
            title = printable(f"hopper-bench {c.scenario} {c.name}")
            out.append(f"::error title={workflow_property(title)}::{workflow_data(f)}")
    for ln in lines:
        out.append(f"::notice title=hopper-bench::{workflow_data(ln)}")
    return "\n".join(out) + "\n"


def _md_cell(v: Any) -> str:
    return printable(str(v)).replace("|", "\\|")


def markdown(title: str, lines: Sequence[str], cases: Sequence[Case], comp: Comparison | None) -> str:
    """Job summary / pull-request comment: verdict, per-scenario table, failures."""
    ok = all(c.ok for c in cases)
    out = [f"## {printable(title)}: {'PASS' if ok else 'FAIL'}", ""]
    if comp is not None:
        out += [
            f"Tracking score (cm, lower is better; each hop lost to a fall is charged a fixed cap), "
            f"baseline `{printable(comp.baseline)}` against `{printable(comp.current)}`. "
            f"A cell fails when it is worse by more than "
            f"{comp.tol_abs_cm} cm + {comp.tol_rel:g} x baseline; the interval is the range of the paired "
            f"per-seed changes.",
            "",
            "| | scenario | seeds | baseline (cm) | current (cm) | change (cm) | per-seed range (cm) "
            "| cells worse | Wilcoxon p |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for s in comp.scenarios:
            ch = s.changes
            p = "–" if s.p_value is None else f"{s.p_value:.3g}"
            out.append(
                f"| {'✅' if s.ok else '❌'} | {_md_cell(s.scenario)} | {len(ch)} | {s.baseline_mean_cm:.4f} "
                f"| {s.current_mean_cm:.4f} | {s.mean_change_cm:+.4f} | {min(ch):+.4f} .. {max(ch):+.4f} "
                f"| {len(s.failed_cells)} | {p} |"
            )
        if comp.unpaired:
            out += ["", f"Not compared (in one run only): {printable(', '.join(comp.unpaired))}"]
        out.append("")
    else:
        out += [f"- {_md_cell(ln)}" for ln in lines] + [""]
    failed = [c for c in cases if not c.ok]
    if failed:
        out += ["### Failures", ""]
        out += [f"- **{_md_cell(c.scenario)} {_md_cell(c.name)}**: {_md_cell('; '.join(c.failures))}" for c in failed]
        out.append("")
    return "\n".join(out)


def report_json(
    command: str,
    cases: Sequence[Case],
    lines: Sequence[str],
    comp: Comparison | None,
    extra: dict[str, Any] | None = None,
) -> str:
    data: dict[str, Any] = {
        "tool": "hopper-bench",
        "command": command,
        "ok": all(c.ok for c in cases),
        "lines": list(lines),
        "cases": [dataclasses.asdict(c) | {"ok": c.ok} for c in cases],
        "comparison": comp.to_json() if comp is not None else None,
    }
    data.update(extra or {})
    return json.dumps(data, indent=2, allow_nan=True) + "\n"


def comparison_png(comp: Comparison) -> bytes:
    """Per-seed tracking score of both runs, one panel per scenario; failing cells red."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(comp.scenarios)
    fig, axes = plt.subplots(1, n, figsize=(max(4.0, 3.6 * n), 3.4), squeeze=False)
    for ax, s in zip(axes[0], comp.scenarios):
        x = list(range(len(s.cells)))
        ax.plot(x, [c.baseline_cm for c in s.cells], "o", color="0.45", label="baseline")
        ax.plot(x, [c.current_cm for c in s.cells], "x", color="tab:blue", label="current", ms=8)
        bad = [i for i, c in enumerate(s.cells) if not c.ok]
        if bad:
            ax.plot(bad, [s.cells[i].current_cm for i in bad], "x", color="tab:red", ms=10, label="worse")
        ax.set_xticks(x, [str(c.seed) for c in s.cells])
        ax.set_xlabel("seed")
        ax.set_title(f"{printable(s.scenario)}: {s.mean_change_cm:+.3f} cm", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("tracking score (cm)")
    axes[0][-1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def write_reports(
    command: str,
    title: str,
    cases: Sequence[Case],
    lines: Sequence[str],
    comp: Comparison | None,
    junit: str | None = None,
    json_path: str | None = None,
    github: bool = False,
    extra: dict[str, Any] | None = None,
) -> None:
    """Write the reports asked for; annotations go to stdout, the job summary is
    appended to $GITHUB_STEP_SUMMARY when that is set."""
    if junit:
        atomic_write(Path(junit), junit_xml(cases))
    if json_path:
        atomic_write(Path(json_path), report_json(command, cases, lines, comp, extra))
    if github:
        print(github_annotations(cases, lines), end="")
        summary = os.environ.get("GITHUB_STEP_SUMMARY")
        if summary:
            with open(summary, "a", encoding="utf-8") as f:
                f.write(markdown(title, lines, cases, comp) + "\n")
