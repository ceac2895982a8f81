"""The figures behind the docs' claims (research/paper_claims.py; issue 23, item 6):
what counts as a settled hop, and the committed report regenerated from the committed
per-hop rows."""

from __future__ import annotations

import json
from pathlib import Path

from research import paper_claims

ROOT = Path(__file__).resolve().parents[2]


def _row(hop: int, target: float, error: float = 0.0, failure: str = "") -> dict:
    return {"hop": hop, "target_height": target, "error": error, "failure": failure}


def test_settled_hops_wait_after_the_start_and_every_target_change_and_stop_at_a_fall() -> None:
    rows = [_row(h, 0.5) for h in range(1, 11)] + [_row(h, 0.6) for h in range(11, 21)]
    hops = [r["hop"] for r in paper_claims.settled(rows)]
    assert hops == [6, 7, 8, 9, 10, 16, 17, 18, 19, 20]
    rows[12]["failure"] = "slip"
    assert [r["hop"] for r in paper_claims.settled(rows)] == [6, 7, 8, 9, 10]


def test_fractions_count_the_hops_within_each_band() -> None:
    rows = [_row(h, 0.5, e) for h, e in enumerate((0.0005, 0.005, 0.015, 0.03), 1)]
    assert paper_claims.fractions(rows) == {"0.1": 0.25, "1": 0.5, "2": 0.75}


def test_the_committed_claims_regenerate_from_the_committed_rows(tmp_path: Path) -> None:
    out = tmp_path / "claims"
    assert paper_claims.main(["--out", str(out), "--csv", str(ROOT / "results" / "paper" / "csv")]) == 0
    ours = out.with_suffix(".md").read_text().splitlines()
    committed = (ROOT / "results" / "paper" / "claims.md").read_text().splitlines()
    # The first lines name the command (here with --csv); the figures are the same.
    assert ours[3:] == committed[3:]


def _top(*angles: tuple[float, float]) -> dict:
    return {f"lateral_050/p{i}": {"theta_td_deg": td, "theta_lo_deg": lo} for i, (td, lo) in enumerate(angles)}


def test_the_sweep_sentence_states_agreement_only_when_the_data_are_within_the_tolerance() -> None:
    tol = paper_claims.SWEEP_TOL_DEG
    assert paper_claims.PAPER_SWEEP_DEG == 15.0 and tol == 1.5

    def sentence(top: dict) -> str:
        return paper_claims.sweep_sentence(top, paper_claims.sweep_check(top))

    every = sentence(_top((15.0, -15.0), (15.0 + tol, -15.0 + tol)))
    assert "to 1.5 deg" in every and "medians over the runs agree" in every and "every run (2 of 2)" in every
    # The 2-D theta-behind readings' sweep: nothing agrees, and no sentence says so.
    none = sentence(_top((9.7, -8.5), (12.0, -11.0)))
    assert "agree" not in none.replace("do not agree", "") and "0 of 2 runs are within it" in none
    assert "`p0`, `p1`" in none
    # Touch-down on the figure, lift-off not: agreement at the one end only.
    half = sentence(_top((15.0, -12.0), (14.8, -12.5), (15.2, -12.2)))
    assert "agrees with it at touch-down, not at lift-off" in half
    # Most runs within, one outside: named, and the medians agree.
    most = sentence(_top((15.0, -15.0), (14.9, -14.8), (9.7, -8.5)))
    assert "medians over the runs agree" in most and "2 of 3 runs are within it" in most and "`p2`" in most


def test_the_committed_sweep_sentence_matches_the_committed_angles() -> None:
    doc = json.loads((ROOT / "results" / "paper" / "claims.json").read_text())
    top = doc["figures"]["top_speed"]
    assert doc["figures"]["sweep_vs_paper"] == paper_claims.sweep_check(top)
    md = (ROOT / "results" / "paper" / "claims.md").read_text()
    assert paper_claims.sweep_sentence(top, paper_claims.sweep_check(top)) in md
