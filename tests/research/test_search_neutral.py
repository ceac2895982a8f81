"""Plant version 4's speed-loop defaults are the neutral search's choice
(research/search_neutral.py; docs/model.md, Foot placement, Version 4's rule of choice)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from hopper_env import PLANT_VERSION, PneumaticHopperEnv
from research import search_neutral

ROOT = Path(__file__).resolve().parents[2]


def test_the_defaults_are_the_best_admissible_point_of_the_committed_search_and_interior() -> None:
    data = json.loads((ROOT / "results/speed/search_neutral.json").read_text())
    grid = data["grid"]
    # The committed file is the grid the script flies now.
    assert {(r["k_v_att"], r["k_ts_l"]) for r in grid} == {
        (kv, kt) for kv in search_neutral.GRID_K_V_ATT for kt in search_neutral.GRID_K_TS_L
    }
    ok = [r for r in grid if r["survives"] and math.isfinite(r["worst_over_tol"])]
    best = min(ok, key=lambda r: r["worst_over_tol"])
    control = json.loads(PneumaticHopperEnv(scenario="lateral_050")._core.config_json())["control"]
    assert PLANT_VERSION == 4
    assert (control["k_v_att"], control["k_ts_l"]) == (best["k_v_att"], best["k_ts_l"]) == (40.0, 0.45)
    # Interior: neither gain at its axis' end, so the grid brackets the choice.
    assert search_neutral.GRID_K_V_ATT[0] < best["k_v_att"] < search_neutral.GRID_K_V_ATT[-1]
    assert search_neutral.GRID_K_TS_L[0] < best["k_ts_l"] < search_neutral.GRID_K_TS_L[-1]
    # The band is measured under version 3's gains, not under the default it chooses.
    assert search_neutral.BAND_CONTROL == {"k_v_att": 20.0, "k_ts_l": 0.65}
