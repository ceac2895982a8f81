"""Scenario resolution: a builtin name or a JSON file, to its name and validated text."""

from __future__ import annotations

import json

from hopper_env.bench.errors import HarnessError


def resolve_scenario(spec: str) -> tuple[str, str]:
    """(name, validated JSON text) of a builtin name or a path to a JSON file."""
    from hopper_env.scenarios import scenario_json

    try:
        text = scenario_json(spec)
    except (ValueError, TypeError, OSError) as e:
        raise HarnessError(f"scenario '{spec}': {e}") from None
    return str(json.loads(text)["name"]), text
