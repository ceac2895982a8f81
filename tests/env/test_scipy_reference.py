"""Physics against an independent implementation: the plant of docs/model.md written
again from the specification with scipy's solve_ivp (tests/reference/
scipy_reference.py) must give the same apex heights as the Rust core."""

from __future__ import annotations

import pytest

from tests.reference import scipy_reference

RUNNING = {
    "name": "running",
    "initial": {"y0": 0.55, "xdot0": 0.6},
    "profile": [{"hops": 10, "y_d": 0.5, "xdot_d": 0.6}],
}


#: The gauge reading: 501 kPa absolute in the chamber, 101 kPa behind the piston.
BACKED = {**RUNNING, "name": "backed", "overrides": {"plant": {"p_0": 5.01e5, "p_back": 1.01e5}}}


@pytest.mark.parametrize(
    "scenario, setting", [("vertical", 0.27), ("vertical", 0.25), (RUNNING, 0.27), (BACKED, 0.275)]
)
def test_apex_heights_agree_with_the_scipy_implementation(scenario: object, setting: float) -> None:
    rtol, atol = 1e-9, 1e-10
    ours, _ = scipy_reference.run_rust(scenario, setting, 8, rtol, atol)
    ref, _ = scipy_reference.run_scipy(scenario, setting, 8, rtol, atol)
    worst = max(abs(a - b) for a, b in zip(ours, ref))
    assert worst < 1e-8, f"apex heights differ by {worst:.2e} m"
    # The hops are real hops, not a degenerate match.
    assert max(ours) - min(ours) > 1e-3 or abs(ours[0] - 0.55) > 1e-3
