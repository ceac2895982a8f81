"""The foot-placement oracle (research/placement_oracle.py; docs/model.md, Foot
placement): its knob moves the hop's speed, it reproduces the loop when it does not
intervene, and the findings plant version 3's loop rests on: with version 2's gains,
holding each hop's speed within 0.03 m/s under the literal period-2 1D controller loses
the gait on lateral_050 before the ramp ends; with version 3's attitude damping the
deadbeat placement holds it, and its offsets are the stance-time correction that
k_ts_l makes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from research import placement_oracle, speed_loop

V2 = placement_oracle.LOOPS["v2"][0]
DAMPED = placement_oracle.LOOPS[placement_oracle.FIT_LOOP][0]


def test_without_a_band_the_oracle_is_the_loop_bit_for_bit() -> None:
    ours = placement_oracle.run("lateral_045", "paper_1d", math.inf)
    loop = speed_loop.run("lateral_045", "paper_1d", {})
    assert ours["speeds"] == loop["speeds"]
    assert ours["failure"] == loop["failure"] == ""
    assert not any(ours["offsets"])


def test_the_deadbeat_oracle_puts_every_hop_on_its_target_speed() -> None:
    r = placement_oracle.run("lateral_045", "paper_1d", 0.0, max_hops=30)
    err = np.abs(np.array(r["speeds"]) - np.array(r["targets"]))
    assert len(err) == 30 and err.max() < 1e-6
    # The period-2 gait needs a placement that alternates with it, more as the speed grows:
    # the alternation grows 1.71-fold over hops 11-30 under plant version 4 (over 2-fold
    # under version 3), held here at 1.4.
    step = np.diff(r["offsets"][10:])
    assert np.all(step[:-1] * step[1:] < 0.0)
    assert abs(step[-1]) > 1.4 * abs(step[0]) > 0.0


def test_with_version_2_gains_holding_each_hop_loses_the_literal_1d_gait_on_lateral_050() -> None:
    r = placement_oracle.run("lateral_050", "paper_1d", speed_loop.RAMP_TOL, control=V2)
    assert r["failure"], "the per-hop band held to the end: the finding in docs/model.md is out of date"
    assert len(r["speeds"]) < r["ramp_hops"]
    err = np.abs(np.array(r["speeds"]) - np.array(r["targets"]))[: len(r["speeds"]) - 5]
    assert err.max() <= speed_loop.RAMP_TOL + 1e-9
    # The offsets it needed grew to the edge of the oracle's range.
    assert max(abs(x) for x in r["offsets"]) >= 0.9 * placement_oracle.GRID[-1]


def test_with_the_damping_the_deadbeat_offsets_are_the_stance_time_correction() -> None:
    r = placement_oracle.run("lateral_050", "paper_1d", 0.0, max_hops=60, control=DAMPED)
    assert not r["failure"]
    err = np.abs(np.array(r["speeds"]) - np.array(r["targets"]))
    assert err.max() < 1e-6
    # The slope these offsets imply (0.55 s/m) is near the searched k_ts_l of plant
    # versions 4 (0.45 s/m) and 3 (0.65 s/m; docs/model.md, Foot placement).
    k_ts_l, rms = placement_oracle.fit([r], c_n=placement_oracle.default_gains()["c_n"])
    assert 0.45 < k_ts_l < 0.75, k_ts_l
    assert rms < 1e-3
    assert max(abs(x) for x in r["offsets"]) < 0.01


def test_the_oracle_needs_the_integral_term() -> None:
    with pytest.raises(ValueError, match="k_i_xdot"):
        placement_oracle.run("lateral_045", "paper_1d", 0.0, max_hops=1, control={"k_i_xdot": 0.0})
