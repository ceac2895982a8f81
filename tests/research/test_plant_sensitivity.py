"""The plant-sensitivity report (research/plant_sensitivity.py; issue 23, item 2): its
rank statistics on hand-made rankings, that its speed-loop variants change the plant,
and a tiny end-to-end run that writes every section."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hopper_env.bench.referee import run_episode
from hopper_env.scenarios import load_scenario
from research import plant_sensitivity as ps


def test_kendall_tau_is_one_for_the_same_ranking_and_minus_one_for_its_reverse() -> None:
    r = ["a", "b", "c", "d"]
    assert ps.kendall_tau(r, r) == pytest.approx(1.0)
    assert ps.kendall_tau(r, r[::-1]) == pytest.approx(-1.0)
    # One adjacent swap of four: 5 concordant pairs, 1 discordant, tau = 4 / 6.
    assert ps.kendall_tau(r, ["a", "c", "b", "d"]) == pytest.approx(4 / 6)


def test_kendall_tau_refuses_rankings_of_different_policies() -> None:
    with pytest.raises(ValueError, match="same distinct policies"):
        ps.kendall_tau(["a", "b"], ["a", "c"])


def test_flips_name_exactly_the_pairs_whose_order_changes() -> None:
    assert ps.flips(["a", "b", "c"], ["a", "b", "c"]) == []
    assert ps.flips(["a", "b", "c"], ["a", "c", "b"]) == [("b", "c")]
    assert ps.flips(["a", "b", "c"], ["c", "b", "a"]) == [("a", "b"), ("a", "c"), ("b", "c")]
    # Over several rankings, a pair is listed once if any two disagree on it.
    table = ps.flip_table({"x": ["a", "b", "c"], "y": ["a", "b", "c"], "z": ["b", "a", "c"]})
    assert table == [("a", "b")]


def _lateral_short(hops: int = 30) -> dict:
    sc = load_scenario("lateral_050")
    sc["profile"] = [{"hops": hops, "y_d": 0.5, "xdot_d": 0.0, "xdot_d_end": 1.0}]
    return sc


def _speeds(control: dict | None, scenario: dict | str) -> list[float]:
    r = run_episode(ps.variant_scenario(scenario, control), "paper_1d", 0)
    return [row["speed"] for row in r.rows]


def test_the_speed_loop_variants_change_the_lateral_plant() -> None:
    v2, v3 = ps.VARIANTS["version 2"][0], ps.VARIANTS["version 3"][0]
    a, b = _speeds(v2, _lateral_short()), _speeds(v3, _lateral_short())
    assert len(a) == len(b) == 30
    assert max(abs(x - y) for x, y in zip(a, b)) > 1e-3


def test_the_speed_loop_variants_leave_vertical_hopping_alone() -> None:
    # Measured: vertical hopping stays at zero speed and level, where the stance-time
    # feedforward (scaled by the speed) and the attitude damping (of the pitch rate)
    # act on zeros, so the variants fly the same episode to the bit.
    v2, v3 = ps.VARIANTS["version 2"][0], ps.VARIANTS["version 3"][0]
    a = run_episode(ps.variant_scenario("vertical_short", v2), "paper_1d", 0).rows
    b = run_episode(ps.variant_scenario("vertical_short", v3), "paper_1d", 0).rows
    assert [r["apex_height"] for r in a] == [r["apex_height"] for r in b]


def test_a_tiny_run_writes_every_section(tmp_path: Path) -> None:
    out = tmp_path / "sens"
    variants = {k: ps.VARIANTS[k] for k in ("version 2", "version 3", "default")}
    doc = ps.report(
        out,
        "test",
        ["fixed", "paper_1d"],
        [_lateral_short(20)],
        [0],
        variants=variants,
        table_policies=["fixed", "paper_1d"],
        readings=(),
        bases=("lateral_050",),
        workers=1,
        progress=False,
    )
    md = (out.with_suffix(".md")).read_text()
    for heading in (
        "## Variants",
        "## Table IV under each variant",
        "## The leaderboard's ranking under each speed-loop variant",
        "## Rank correlation",
        "## Pairs whose order flips",
        "## Which conclusions survive",
    ):
        assert heading in md
    saved = json.loads(out.with_suffix(".json").read_text())
    assert saved["results"]["kendall_tau"] == doc["results"]["kendall_tau"]
    assert len(saved["results"]["kendall_tau"]) == 3  # every pair of three variants
    assert all(abs(t["tau"]) == pytest.approx(1.0) for t in saved["results"]["kendall_tau"])
    assert set(saved["default_gains"]) == set(ps.SPEED_GAINS)
    assert "`paper_1d`" in md and "`fixed`" in md


def test_every_policy_a_claim_names_is_flown_in_table_iv() -> None:
    # A renamed baseline would drop its claims from the report; the full run refuses it.
    assert set(ps.claim_policies()) <= set(ps.table_iv_policies())
    with pytest.raises(SystemExit, match="paper_1d"):
        ps.check_claims(["fixed"])
