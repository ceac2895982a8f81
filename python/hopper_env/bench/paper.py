"""The paper's reference figures and the experiments ``hopper-bench reproduce`` runs."""

from __future__ import annotations

#: The paper's Table IV (average absolute error cm, average relative error %).
PAPER_TABLE_IV = {
    ("paper_2d_theta_behind", "lateral_050"): (0.62, 1.24),
    ("paper_2d_theta_behind", "lateral_045"): (0.40, 0.89),
    ("paper_1d", "lateral_050"): (0.21, 0.42),
    ("paper_1d", "lateral_045"): (0.13, 0.28),
}

#: The lateral scenarios of Table IV with their desired apex height (m), in table order.
TABLE_IV_SCENARIOS = (("lateral_050", 0.50), ("lateral_045", 0.45))

#: Table IV's controllers, in table order, with the names the table gives them.
TABLE_IV_CONTROLLERS = {"paper_2d_theta_behind": "2D model (paper_2d_theta_behind)", "paper_1d": "1D model (paper_1d)"}

#: The scenarios of the paper's figures, in the order they are run and plotted.
REPRODUCE_SCENARIOS = ("vertical", "lateral_050", "lateral_045")

#: The policies ``reproduce`` runs, in order: the literal models, the fixed setting,
#: the exact touch-down variants and the oracle (the other readings in
#: ``baselines.NAMES`` are not part of this table).
REPRODUCE_POLICIES = ("paper_1d", "paper_2d_theta_behind", "fixed", "exact_td_1d", "exact_td_2d", "oracle")

#: The title of each scenario's plot.
PLOT_TITLES = {
    "vertical": "Vertical hopping (paper Fig. 3): dropped from 0.75 m; paper_2d_theta_behind equals paper_1d here",
    "lateral_050": "Lateral hopping, target 0.50 m, speed ramp 0 to 1 m/s (paper Fig. 4)",
    "lateral_045": "Lateral hopping, target 0.45 m, speed ramp 0 to 1 m/s (paper Fig. 4)",
}

#: Rows of the readings table (``readings.md``), in order: the literal models, each
#: reading alone, then the combinations (see docs/baselines.md, Readings), with what
#: each changes from the paper's Section III.
READING_ROWS = {
    "paper_1d": "literal Eq. 4",
    "paper_1d_fixed_point": "fixed point",
    "paper_1d_measured_apex": "measured apex",
    "exact_td_1d": "fixed point + measured apex",
    "paper_2d_theta_behind": "literal Eqs. 2-3, theta from the ground behind",
    "paper_2d_theta_ahead": "literal Eqs. 2-3, theta from the ground ahead",
    "paper_2d_theta_behind_symmetric_lo": "symmetric lift-off angle",
    "paper_2d_theta_behind_fixed_point": "fixed point",
    "paper_2d_theta_ahead_fixed_point": "theta ahead + fixed point",
    "paper_2d_theta_ahead_symmetric_lo": "theta ahead + symmetric angle",
    "paper_2d_theta_behind_symmetric_lo_fixed_point": "symmetric angle + fixed point",
    "paper_2d_theta_ahead_symmetric_lo_fixed_point": "theta ahead + symmetric angle + fixed point",
    "exact_td_2d": "fixed point + measured apex",
}

#: Columns of the readings table: the scenarios with their desired apex (m); vertical
#: changes the target, so it has none.
READING_SCENARIOS = (("lateral_050", 0.50), ("lateral_045", 0.45), ("vertical", None))

#: Rows of the plant-readings table, run with the models told the plant.
PLANT_READING_POLICIES = (
    "paper_1d",
    "paper_1d_fixed_point",
    "paper_2d_theta_ahead_symmetric_lo_fixed_point",
    "exact_td_1d",
)

#: The plant and profile readings (``configs/<lateral scenario>_<reading>.json``), in
#: table order, with what each changes.
PLANT_READINGS = {
    "gauge": "P_0 read as gauge: p_0 = 501 kPa absolute, p_back = 101 kPa",
    "adiabatic": "adiabatic air spring: n_poly = 1.4",
    "i_s_02": "body inertia I_s = 0.2 kg m^2",
    "i_s_06": "body inertia I_s = 0.6 kg m^2",
    "ramp150": "speed ramped over all 150 hops, no hold (nominal plant)",
}

#: The lateral scenarios each plant reading is applied to.
PLANT_READING_BASES = ("lateral_050", "lateral_045")

#: The files ``reproduce`` writes beside table_iv.md, the plots, summary.json and csv/.
READINGS_FILES = ("readings.md", "readings.json", "readings.csv", "stability.png", "stability.md")
