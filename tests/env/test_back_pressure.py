"""The back pressure on the piston, `plant.p_back` (docs/model.md, Air spring), through
the binding: scenarios set it, validation names it, and the literal 1-D loop under the
consistent gauge reading (issue 23, Measured 5)."""

from __future__ import annotations

import json

import pytest

import hopper_env
from hopper_env.stability import return_map

GAUGE = {"p_0": 5.01e5, "p_back": 1.01e5}


def _stability(over: dict[str, float]) -> dict:
    return {"name": "gauge", "profile": [{"hops": 1, "y_d": 0.50}], "overrides": {"plant": over}}


def test_gauge_scenarios_carry_the_back_pressure_and_the_default_has_none() -> None:
    for name in ("lateral_050_gauge", "lateral_045_gauge"):
        cfg = json.loads(hopper_env.PneumaticHopperEnv(scenario=name).unwrapped.core.config_json())
        assert (cfg["plant"]["p_0"], cfg["plant"]["p_back"]) == (5.01e5, 1.01e5)
    cfg = json.loads(hopper_env.PneumaticHopperEnv(scenario="lateral_050").unwrapped.core.config_json())
    assert cfg["plant"]["p_back"] == 0.0


def test_back_pressure_above_the_supply_is_one_clear_error() -> None:
    with pytest.raises(ValueError, match=r"plant\.p_back = 500000 is out of range; allowed \[0, 400000\]"):
        hopper_env.PneumaticHopperEnv(scenario="vertical", overrides={"plant": {"p_back": 5e5}})


def test_literal_loop_under_the_consistent_gauge_reading() -> None:
    # The model keeps the printed F = K_s / L. Told K_s from the force at L_max
    # (A_p 400 kPa L_max) the literal loop stays period-2 unstable, as the issue's
    # reduced model says (about -1.5); told K_s from the absolute 501 kPa it mis-models the
    # spring by A_p p_back and settles, barely, off its target.
    told_gauge = return_map("paper_1d", 0.50, scenario=_stability(GAUGE), params={"p_0": 4.0e5})
    assert told_gauge.dominant.imag == 0 and -1.6 < told_gauge.dominant.real < -1.4
    told_abs = return_map("paper_1d", 0.50, scenario=_stability(GAUGE), params=GAUGE)
    assert -1.0 < told_abs.dominant.real < -0.9
    assert abs(told_abs.fixed_point[0] - 0.50) > 5e-3
