"""The documentation tables of `PneumaticHopperEnv` match the layout tables of the core
(`_core.OBS_*`, `_core.INFO_*`), and the tables agree with what the environment returns."""

from __future__ import annotations

import re

import numpy as np

import hopper_env
from conftest import SHORT
from hopper_env import _core, doc_tables
from hopper_env.env import PneumaticHopperEnv


def _section(title: str) -> str:
    return doc_tables.section(title)


def _table(title: str) -> list[list[str]]:
    """The rows of the markdown table in a docstring section, without header and rule
    (the reader the documentation site's environment cards use too)."""
    return doc_tables.table(title)


def _name(cell: str) -> str:
    assert cell.startswith("`") and cell.endswith("`"), cell
    return cell[1:-1]


def test_observation_table_matches_the_core() -> None:
    rows = _table("Observation Space")
    assert [int(r[0]) for r in rows] == list(range(_core.OBS_DIM))
    assert [_name(r[1]) for r in rows] == list(_core.OBS_NAMES)
    assert tuple(r[3] for r in rows) == _core.OBS_UNITS
    assert f"({_core.OBS_DIM},)" in _section("Observation Space")


def test_info_table_matches_the_core() -> None:
    rows = _table("Info")
    assert tuple(_name(r[0]) for r in rows) == _core.INFO_KEYS
    assert tuple(r[2] for r in rows) == _core.INFO_UNITS
    flags = tuple(_name(r[0]) for r in rows if r[1] == "bool")
    assert flags == _core.INFO_BOOL_KEYS
    counts = tuple(_name(r[0]) for r in rows if r[1] == "int")
    assert counts == _core.INFO_INT_KEYS == ("hop", "integrator_steps")
    texts = {_name(r[0]) for r in rows if r[1] == "str or None"}
    assert texts == {"failure", "failure_detail"}
    assert all(r[1] in ("float", "bool", "int", "str or None") for r in rows)


def test_failure_reasons_in_the_docstring_are_the_cores() -> None:
    listed = re.findall(r'`"(\w+)"`', _section("Episode End"))
    assert tuple(listed) == _core.FAILURE_REASONS


def test_info_keys_and_kinds_match_a_step() -> None:
    env = PneumaticHopperEnv(scenario=SHORT)
    env.reset(seed=0)
    info = env.step(np.array([0.25], dtype=np.float32))[4]
    assert tuple(info) == _core.INFO_KEYS
    for key in _core.INFO_KEYS:
        if key in _core.INFO_BOOL_KEYS:
            assert type(info[key]) is bool, key
        elif key in _core.INFO_INT_KEYS:
            assert type(info[key]) is int, key
        elif key in ("failure", "failure_detail"):
            assert info[key] is None, key
        else:
            assert type(info[key]) is float, key


def test_tables_have_one_entry_per_column() -> None:
    assert len(_core.OBS_NAMES) == len(_core.OBS_UNITS) == len(_core.OBS_LOW) == _core.OBS_DIM
    assert len(_core.OBS_HIGH) == _core.OBS_DIM
    assert len(_core.INFO_UNITS) == len(_core.INFO_KEYS)
    assert len(_core.STATE_NAMES) == _core.STATE_DIM
    cols = _core.PATH_COLUMNS
    assert cols == ("t", *_core.STATE_NAMES, "phase")
    assert _core.PHASE_NAMES == ("descent", "stance", "ascent")
    assert isinstance(_core.PLANT_VERSION, int) and _core.PLANT_VERSION >= 1
    assert hopper_env.PLANT_VERSION == _core.PLANT_VERSION


def test_path_columns_name_the_recorded_path() -> None:
    env = PneumaticHopperEnv(scenario=SHORT, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([0.25], dtype=np.float32))
    core = env.unwrapped.core
    path = core.last_path()
    col = {name: i for i, name in enumerate(_core.PATH_COLUMNS)}
    assert path.shape[1] == len(_core.PATH_COLUMNS)
    assert np.all(np.diff(path[:, col["t"]]) >= 0)
    assert path[-1, col["t"]] == core.sim_time
    state = core.sim_state()
    for i, name in enumerate(_core.STATE_NAMES):
        assert path[-1, col[name]] == state[i], name
    phases = [_core.PHASE_NAMES[int(c)] for c in path[:, col["phase"]]]
    # One hop from an apex (the start point ends the ascent before it): descent, then
    # stance, then ascent, in that order.
    firsts = [p for k, p in enumerate(phases) if k == 0 or phases[k - 1] != p]
    assert firsts[-3:] == ["descent", "stance", "ascent"]
    assert set(firsts[:-3]) <= {"ascent"}
