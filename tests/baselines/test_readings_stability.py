"""The readings of the paper's controllers, plant parameters told to the models, and the
return-map stability analysis."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hopper_env import HopperEnvError, baselines
from hopper_env.bench import stability_figure
from hopper_env.bench.cli import main
from hopper_env.bench.referee import run_episode
from hopper_env.stability import return_map

#: The readings beside the literal paper_1d / paper_2d_theta_behind (docs/baselines.md, Readings).
READINGS = [
    n for n in baselines.MODEL_NAMES if n.startswith(("paper_1d_", "paper_2d_")) and n != "paper_2d_theta_behind"
]


def test_every_reading_is_registered_and_named_by_its_changes() -> None:
    assert len(READINGS) == 9
    for name in READINGS:
        assert name in baselines.NAMES
        assert any(part in name for part in ("fixed_point", "measured_apex", "theta_ahead", "symmetric_lo"))
    assert "fixed" not in baselines.MODEL_NAMES and "oracle" not in baselines.MODEL_NAMES


def test_make_takes_plant_params_validated_like_scenario_overrides() -> None:
    obs = np.array([0.5, 0, 0, 0, 0.55, 0, 0.262, np.pi / 2, np.pi / 2, 1.85, 0, 0.15, 0.31, -1.8, 0.335, np.pi / 2])
    nominal = baselines.make("paper_1d")(obs)
    heavy = baselines.make("paper_1d", params={"m_s": 9.2})
    assert heavy.params == {"m_s": 9.2}
    assert heavy(obs) != nominal
    # The nominal values given explicitly are the nominal model, bit for bit.
    assert baselines.make("paper_1d", params={"m_s": 8.375})(obs) == nominal
    with pytest.raises(HopperEnvError, match=r"overrides\.plant\.mass: unknown parameter"):
        baselines.make("paper_1d", params={"mass": 9.0})
    with pytest.raises(HopperEnvError, match=r"plant\.m_s = -1 is out of range"):
        baselines.make("paper_1d", params={"m_s": -1.0})
    with pytest.raises(ValueError, match="finite"):
        baselines.make("paper_1d", params={"m_s": float("nan")})
    with pytest.raises(TypeError, match="only the model baselines"):
        baselines.make("fixed", params={"m_s": 9.2})


def test_model_knows_plant_changes_only_model_baselines_on_a_mismatch_scenario(tmp_path: Path) -> None:
    default = run_episode("vertical_mismatch", "paper_1d", 0)
    told = run_episode("vertical_mismatch", "paper_1d", 0, model_knows_plant=True)
    assert default.model_plant is None
    assert told.model_plant == {"m_s": 9.2, "m_u": 0.27, "mu_k": 7.0, "n_poly": 1.4}
    assert [r["action"] for r in told.rows] != [r["action"] for r in default.rows]
    fixed = run_episode("vertical_mismatch", "fixed", 0, model_knows_plant=True)
    assert fixed.model_plant is None
    # On a scenario without plant overrides, the told model is the nominal one.
    a = run_episode("vertical_short", "exact_td_1d", 0, model_knows_plant=True)
    b = run_episode("vertical_short", "exact_td_1d", 0)
    assert a.model_plant == {} and a.rows == b.rows
    out = tmp_path / "run"
    args = ["run", "--scenario", "vertical_mismatch", "--policy", "paper_1d", "--quiet", "--workers", "1"]
    assert main([*args, "--out", str(out), "--model-knows-plant"]) == 0
    rec = json.loads((out / "summary.json").read_text())
    recs = rec if isinstance(rec, list) else rec.get("runs", rec.get("records"))
    assert recs[0]["model_plant"]["n_poly"] == 1.4
    assert (
        main(
            [
                "score",
                "--scenario",
                "vertical_mismatch",
                "--policy",
                "paper_1d",
                "--model-knows-plant",
                "--max-abs-error-cm",
                "50",
            ]
        )
        == 0
    )


def test_return_map_of_the_literal_1d_loop_has_an_eigenvalue_below_minus_one() -> None:
    m = return_map("paper_1d", 0.50)
    assert m.state_names == ("y_max", "l_td")
    assert m.jacobian.shape == (2, 2)
    assert m.dominant.imag == 0 and m.dominant.real < -1.0
    assert not m.stable
    fp = return_map(baselines.make("paper_1d_fixed_point"), 0.50)
    assert fp.stable
    # A stiffer spring, plant and model together, stabilises the literal loop.
    over = {"p_0": 6.5e5}
    sc = {"name": "stiff", "profile": [{"hops": 1, "y_d": 0.5}], "overrides": {"plant": over}}
    assert return_map("paper_1d", 0.50, scenario=sc, params=over).stable
    with pytest.raises(ValueError, match="target"):
        return_map("paper_1d", 0.1)
    with pytest.raises(HopperEnvError, match="unknown policy"):
        return_map("oracle", 0.5)


def test_stability_sweep_crosses_minus_one_near_the_analytic_criterion(tmp_path: Path) -> None:
    s = stability_figure.sweep("paper_1d", 0.50, p_0=[4e5, 5.5e5, 7e5])
    d = s.dominant()
    assert d[0] < -1.0 < d[-1] and np.all(np.diff(d) > 0)
    p_cross = stability_figure.crossing(np.array(s.p_0), d, -1.0)
    p_star = stability_figure.crossing(np.array(s.p_0), stability_figure.touchdown_force_ratio(s), 3.7)
    assert p_cross is not None and p_star is not None
    assert abs(p_cross - p_star) < 0.1 * p_star
    png = stability_figure.figure([s])
    assert png.startswith(b"\x89PNG")


def test_a_deprecated_policy_name_runs_its_new_name_and_is_recorded_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # docs/baselines.md, Renamed readings: --policy paper_2d runs paper_2d_theta_behind.
    args = ["run", "--scenario", "vertical_short", "--quiet", "--workers", "1"]
    assert main([*args, "--policy", "paper_2d", "--out", str(tmp_path / "old")]) == 0
    old = capsys.readouterr()
    assert "policy 'paper_2d' is deprecated, running 'paper_2d_theta_behind'" in old.err
    assert main([*args, "--policy", "paper_2d_theta_behind", "--out", str(tmp_path / "new")]) == 0
    new = capsys.readouterr()
    scores = [line for line in old.out.splitlines() if "tracking score" in line]
    assert scores and scores[0].startswith("vertical_short paper_2d_theta_behind seed 0:")
    assert scores == [line for line in new.out.splitlines() if "tracking score" in line]
