"""Scenario resolution: a builtin name or a JSON file, to its name and validated text."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from hopper_env.bench.errors import HarnessError


def resolve_scenario(spec: str | Mapping[str, Any]) -> tuple[str, str]:
    """(name, validated JSON text) of a builtin name, a path to a JSON file or a
    scenario dict (a sweep's variant)."""
    from hopper_env.scenarios import scenario_json

    try:
        text = scenario_json(spec)
    except (ValueError, TypeError, OSError) as e:
        name = spec.get("name", "?") if isinstance(spec, Mapping) else spec
        raise HarnessError(f"scenario '{name}': {e}") from None
    return str(json.loads(text)["name"]), text
