"""The plant's forward-speed loop under every baseline (research/speed_loop.py;
docs/model.md, Foot placement): the figures issue 9 asks for, and the two ramp
figures that tell a hop-to-hop alternation from a loop that does not track."""

from __future__ import annotations

import math

import pytest

from research import speed_loop

#: Height controllers whose apex does not alternate hop to hop on these scenarios.
STEADY = (
    "fixed",
    "oracle",
    "exact_td_1d",
    "exact_td_2d",
    "paper_1d_fixed_point",
    "paper_2d_theta_behind_fixed_point",
    "paper_2d_theta_behind_symmetric_lo_fixed_point",
    "paper_2d_theta_ahead_symmetric_lo_fixed_point",
)


@pytest.fixture(scope="module")
def figures() -> dict[str, dict[str, float]]:
    return speed_loop.measure({}, speed_loop.CONTROLLERS)


@pytest.mark.parametrize("scenario", speed_loop.SCENARIOS)
def test_every_baseline_that_lasts_holds_the_speed(figures: dict, scenario: str) -> None:
    judged = 0
    for ctl in speed_loop.CONTROLLERS:
        f = figures[f"{scenario}/{ctl}"]
        if f["failure"]:
            continue
        judged += 1
        # Issue 9 asks 0.02 held and 0.03 along the ramp; plant version 4 measures at most
        # 0.0097 held, 0.0187 per hop and 0.0157 over a stride (results/speed/speed_loop.md,
        # paper_2d_theta_behind_symmetric_lo on lateral_050), held here with a margin of
        # about 1.3-1.5.
        assert abs(f["held"]) <= 0.013, f"{ctl}: held {f['held']:+.4f} m/s"
        assert f["ramp"] <= 0.025, f"{ctl}: ramp per hop {f['ramp']:.4f} m/s"
        assert f["stride"] <= 0.02, f"{ctl}: stride {f['stride']:.4f} m/s"
    # Under plant version 4 every baseline lasts both lateral scenarios (under version 3
    # paper_2d_theta_behind and its symmetric-angle reading slipped on lateral_050).
    assert judged == len(speed_loop.CONTROLLERS)


@pytest.mark.parametrize("scenario", speed_loop.SCENARIOS)
def test_steady_controllers_track_the_ramp_hop_by_hop(figures: dict, scenario: str) -> None:
    for ctl in STEADY:
        f = figures[f"{scenario}/{ctl}"]
        assert not f["failure"], f"{ctl}: {f['failure']}"
        assert f["ramp"] <= 0.004, f"{ctl}: ramp {f['ramp']:.4f} m/s"
        # Without an alternation the two ramp figures agree.
        assert math.isclose(f["ramp"], f["stride"], abs_tol=1e-3)


def test_the_period_2_literal_1d_loop_keeps_its_speed_hop_by_hop(figures: dict) -> None:
    """Its apex still alternates (docs/baselines.md), but the setting feedforward plans each
    stance for the setting it gets, so the speed no longer alternates with it."""
    r = speed_loop.run("lateral_050", "paper_1d", {})
    h = r["apex_heights"][100:120]
    assert min(abs(a - b) for a, b in zip(h, h[1:])) > 0.015
    f = figures["lateral_050/paper_1d"]
    assert not f["failure"]
    assert f["ramp"] <= 0.02 and f["stride"] <= 0.002


def test_without_the_feedforward_and_the_damping_the_speed_alternates() -> None:
    """Plant version 2's gains (k_ts_l = 0, k_v_att = 10): the per-hop figure misses 0.03."""
    f = speed_loop.figures(speed_loop.run("lateral_050", "paper_1d", {"k_ts_l": 0.0, "k_v_att": 10.0}))
    assert not f["failure"]
    assert f["ramp"] > speed_loop.RAMP_TOL > 0.01 > f["stride"]
