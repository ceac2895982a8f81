"""The foot-placement oracle (python/benchmarks/placement_oracle.py; docs/model.md, Foot
placement): its knob moves the hop's speed, it reproduces the loop when it does not
intervene, and the finding the speed-loop figures rest on: under the literal period-2
1D controller on lateral_050, holding each hop's speed within 0.03 m/s loses the gait
before the ramp ends, while on lateral_045 it can be held exactly."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "benchmarks"))
import placement_oracle  # noqa: E402
import speed_loop  # noqa: E402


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
    # The period-2 gait needs a placement that alternates with it, more as the speed grows.
    step = np.diff(r["offsets"][10:])
    assert np.all(step[:-1] * step[1:] < 0.0)
    assert abs(step[-1]) > 2.0 * abs(step[0]) > 0.0


def test_holding_each_hop_within_the_band_loses_the_literal_1d_gait_on_lateral_050() -> None:
    r = placement_oracle.run("lateral_050", "paper_1d", speed_loop.RAMP_TOL)
    assert r["failure"], "the per-hop band held to the end: the finding in docs/model.md is out of date"
    assert len(r["speeds"]) < r["ramp_hops"]
    err = np.abs(np.array(r["speeds"]) - np.array(r["targets"]))[: len(r["speeds"]) - 5]
    assert err.max() <= speed_loop.RAMP_TOL + 1e-9
    # The offsets it needed grew to the edge of the oracle's range.
    assert max(abs(x) for x in r["offsets"]) >= 0.9 * placement_oracle.GRID[-1]


def test_the_oracle_needs_the_integral_term() -> None:
    with pytest.raises(ValueError, match="k_i_xdot"):
        placement_oracle.run("lateral_045", "paper_1d", 0.0, max_hops=1, control={"k_i_xdot": 0.0})
