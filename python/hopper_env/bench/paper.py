"""The paper's reference figures and the experiments ``hopper-bench reproduce`` runs."""

from __future__ import annotations

#: The paper's Table IV (average absolute error cm, average relative error %).
PAPER_TABLE_IV = {
    ("paper_2d", "lateral_050"): (0.62, 1.24),
    ("paper_2d", "lateral_045"): (0.40, 0.89),
    ("paper_1d", "lateral_050"): (0.21, 0.42),
    ("paper_1d", "lateral_045"): (0.13, 0.28),
}

#: The lateral scenarios of Table IV with their desired apex height (m), in table order.
TABLE_IV_SCENARIOS = (("lateral_050", 0.50), ("lateral_045", 0.45))

#: Table IV's controllers, in table order, with the names the table gives them.
TABLE_IV_CONTROLLERS = {"paper_2d": "2D model (paper_2d)", "paper_1d": "1D model (paper_1d)"}

#: The scenarios of the paper's figures, in the order they are run and plotted.
REPRODUCE_SCENARIOS = ("vertical", "lateral_050", "lateral_045")

#: The policies ``reproduce`` runs, in order: the literal models, the fixed setting,
#: the exact touch-down variants and the oracle (the other readings in
#: ``baselines.NAMES`` are not part of this table).
REPRODUCE_POLICIES = ("paper_1d", "paper_2d", "fixed", "exact_td_1d", "exact_td_2d", "oracle")

#: The title of each scenario's plot.
PLOT_TITLES = {
    "vertical": "Vertical hopping (paper Fig. 3): dropped from 0.75 m; paper_2d equals paper_1d here",
    "lateral_050": "Lateral hopping, target 0.50 m, speed ramp 0 to 1 m/s (paper Fig. 4)",
    "lateral_045": "Lateral hopping, target 0.45 m, speed ramp 0 to 1 m/s (paper Fig. 4)",
}
