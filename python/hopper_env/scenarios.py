"""Scenario resolution: a built-in name, a path to a JSON file, or a dict, with
parameter overrides merged in. The Rust core validates the result (unknown keys are
rejected with a message that names them)."""

from __future__ import annotations

import copy
import json
import os
from collections.abc import Mapping
from typing import Any, Union

from . import _core, safe_read

ScenarioLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]

#: Sections of a scenario's ``overrides`` (see ``configs/*.json`` and the core's
#: ``PlantParams``, ``ControlGains`` and ``IntegratorOptions``).
OVERRIDE_SECTIONS = ("plant", "control", "integrator")
#: The plants a scenario's ``model`` names (absent: ``"planar"``; docs/environment3d.md).
MODELS = ("planar", "3d")


def builtin_scenarios(model: str | None = None) -> list[str]:
    """Names of the scenarios shipped in ``configs/`` (embedded in the extension); with
    `model` (``"planar"`` or ``"3d"``) only those written for that plant."""
    names = list(_core.builtin_scenario_names())
    if model is None:
        return names
    if model not in MODELS:
        raise ValueError(f"model must be one of {list(MODELS)}, got {model!r}")
    return [n for n in names if scenario_model(_core.builtin_scenario(n)) == model]


def scenario_model(text: str) -> str:
    """``"planar"`` or ``"3d"``: the plant a scenario's JSON `text` is written for."""
    return str(json.loads(text).get("model", "planar"))


def load_scenario(scenario: ScenarioLike) -> dict[str, Any]:
    """The scenario as a dict: a built-in name, a path to a JSON file, or a dict."""
    if isinstance(scenario, Mapping):
        return copy.deepcopy(dict(scenario))
    if isinstance(scenario, (str, os.PathLike)):
        name = os.fspath(scenario)
        if not isinstance(name, str):
            raise TypeError(f"scenario path must be text, got {type(name).__name__}")
        if name in _core.builtin_scenario_names():
            text = _core.builtin_scenario(name)
        elif name.endswith(".json") or os.sep in name or os.path.exists(name):
            # Read here, checked as every input file (a FIFO or /dev/zero is refused),
            # then parsed and validated by the core as `scenario_from_file` would.
            text = _core.validate_scenario(safe_read.read_text(name, "scenario file", safe_read.SCENARIO_BYTES_MAX))
        else:
            # Raises the core's "unknown scenario 'x'; known: ..." error.
            text = _core.builtin_scenario(name)
        loaded = json.loads(text)
        assert isinstance(loaded, dict)
        return loaded
    raise TypeError(f"scenario must be a built-in name, a path to a JSON file or a dict, got {type(scenario).__name__}")


def merge_overrides(scenario: dict[str, Any], overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    """Merges ``overrides`` ({section: {parameter: value}}) into the scenario's own
    overrides, parameter by parameter; returns a new dict."""
    out = copy.deepcopy(scenario)
    if overrides is None:
        return out
    if not isinstance(overrides, Mapping):
        raise TypeError(f"overrides must be a dict like {{'plant': {{'m_s': 9.0}}}}, got {type(overrides).__name__}")
    # Only a missing key means "none"; `[]` or `null` are rejected, as by the core.
    merged = out.get("overrides", {})
    if not isinstance(merged, dict):
        raise TypeError(f"the scenario's overrides must be a dict, got {type(merged).__name__}")
    merged = dict(merged)
    for section, values in overrides.items():
        if section not in OVERRIDE_SECTIONS:
            raise ValueError(f"overrides.{section}: unknown section; known: {', '.join(OVERRIDE_SECTIONS)}")
        if not isinstance(values, Mapping):
            raise TypeError(f"overrides.{section} must be a dict of parameter values, got {type(values).__name__}")
        base = merged.get(section, {})
        if not isinstance(base, dict):
            raise TypeError(f"the scenario's overrides.{section} must be a dict, got {type(base).__name__}")
        merged[section] = {**base, **dict(values)}
    out["overrides"] = merged
    return out


def _json_default(value: Any) -> Any:
    """numpy scalars and arrays in a scenario dict become plain numbers and lists."""
    tolist = getattr(value, "tolist", None)
    if callable(tolist) and type(value).__module__ == "numpy":
        return tolist()
    raise TypeError(f"scenario value {value!r} of type {type(value).__name__} is not a number")


def scenario_json(scenario: ScenarioLike, overrides: Mapping[str, Any] | None = None) -> str:
    """Validated, normalised scenario JSON for the Rust core."""
    d = merge_overrides(load_scenario(scenario), overrides)
    try:
        text = json.dumps(d, allow_nan=False, default=_json_default)
    except ValueError as e:
        raise ValueError(f"scenario values must be finite numbers: {e}") from None
    return _core.validate_scenario(text)


def resolve_scenario(spec: str | Mapping[str, Any]) -> tuple[str, str]:
    """(name, validated JSON text) of a builtin name, a path to a JSON file or a
    scenario dict (a sweep's variant), for the harness: a bad one is its one-line
    ``HarnessError`` naming the scenario (docs/harness.md)."""
    from .bench.errors import HarnessError

    try:
        text = scenario_json(spec)
    except (ValueError, TypeError, OSError) as e:
        name = spec.get("name", "?") if isinstance(spec, Mapping) else spec
        raise HarnessError(f"scenario '{name}': {e}") from None
    return str(json.loads(text)["name"]), text


def draws_from_seed(text: str) -> bool:
    """Whether a validated scenario (its JSON `text`, from ``resolve_scenario``) draws
    anything from its seed: a jittered drop height, random targets, pushes or any noise. One that
    does not flies the same episode under every seed (docs/harness.md, Leaderboard,
    Protocol); tests/env/test_scenarios_seed.py checks this rule against the core."""
    sc = json.loads(text)
    jitter = float(sc.get("initial", {}).get("y0_jitter", 0.0)) > 0.0
    noise = any(float(v) > 0.0 for v in sc.get("noise", {}).values())
    return jitter or noise or sc.get("random_targets") is not None or sc.get("pushes") is not None
