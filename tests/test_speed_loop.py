"""The plant's forward-speed loop under every baseline (python/benchmarks/speed_loop.py;
docs/model.md, Foot placement): the figures issue 9 asks for, and the two ramp
figures that tell a hop-to-hop alternation from a loop that does not track."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "benchmarks"))
import speed_loop  # noqa: E402

#: Height controllers whose apex does not alternate hop to hop on these scenarios.
STEADY = (
    "fixed",
    "oracle",
    "exact_td_1d",
    "exact_td_2d",
    "paper_1d_fixed_point",
    "paper_2d_fixed_point",
    "paper_2d_symmetric_lo_fixed_point",
    "paper_2d_kinematic_symmetric_lo_fixed_point",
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
        assert abs(f["held"]) <= speed_loop.HELD_TOL, f"{ctl}: held {f['held']:+.4f} m/s"
        # The speed over a stride tracks the ramp for all but the 2D variant with both
        # the kinematic rate and the symmetric lift-off angle (0.034 m/s on lateral_050).
        if ctl != "paper_2d_kinematic_symmetric_lo":
            assert f["stride"] <= speed_loop.RAMP_TOL, f"{ctl}: stride {f['stride']:.4f} m/s"
    assert judged >= 10


@pytest.mark.parametrize("scenario", speed_loop.SCENARIOS)
def test_steady_controllers_track_the_ramp_hop_by_hop(figures: dict, scenario: str) -> None:
    for ctl in STEADY:
        f = figures[f"{scenario}/{ctl}"]
        assert not f["failure"], f"{ctl}: {f['failure']}"
        assert f["ramp"] <= 0.01, f"{ctl}: ramp {f['ramp']:.4f} m/s"
        # Without an alternation the two ramp figures agree.
        assert math.isclose(f["ramp"], f["stride"], abs_tol=1e-3)


def test_the_period_2_literal_1d_loop_alternates_speed_but_not_its_stride(figures: dict) -> None:
    f = figures["lateral_050/paper_1d"]
    assert not f["failure"]
    assert f["ramp"] > 0.03 > 0.01 > f["stride"]
