"""The figures behind the docs' claims (research/paper_claims.py; issue 23, item 6):
what counts as a settled hop, and the committed report regenerated from the committed
per-hop rows."""

from __future__ import annotations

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
