"""Where a result came from: package version, git commit, scenario hash."""

from __future__ import annotations

import subprocess
from pathlib import Path


def package_version() -> str:
    from hopper_env import __version__

    return __version__


def scenario_hash(text: str) -> str:
    """The hash of a validated scenario's JSON text, as the core computes it."""
    from hopper_env import _core

    return _core.scenario_hash(text)


def git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            cwd=Path(__file__).resolve().parent,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None
