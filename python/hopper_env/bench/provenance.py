"""Where a result came from: package version, git commit, scenario hash."""

from __future__ import annotations

import platform
import re
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any


def package_version() -> str:
    from hopper_env import __version__

    return __version__


def scenario_hash(text: str) -> str:
    """The hash of a validated scenario's JSON text, as the core computes it."""
    from hopper_env import _core

    return _core.scenario_hash(text)


def versions(*packages: str) -> dict[str, Any]:
    """hopper_env's version and plant version, each of `packages`' installed version
    (None when not installed), and Python's: what a result's numbers depend on."""
    from hopper_env import _core

    out: dict[str, Any] = {"hopper_env": package_version(), "plant_version": _core.PLANT_VERSION}
    for pkg in packages:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    out["python"] = platform.python_version()
    return out


def git_commit(package_dir: Path | None = None, cwd: Path | None = None, build_commit: str | None = "") -> str | None:
    """The commit of this project that the results come from, or None.

    The commit the extension was built from (``_core.BUILD_COMMIT``, recorded by
    python/build.rs) when the build knew it; else the HEAD of the repository holding the
    running package or of the working directory, and only when that repository is this
    project: a wheel installed under some other repository records None, not that
    repository's commit. `build_commit` replaces ``_core.BUILD_COMMIT`` in tests.
    """
    if build_commit == "":
        from hopper_env import _core

        build_commit = _core.BUILD_COMMIT
    if build_commit:
        return build_commit
    for d in (package_dir or Path(__file__).resolve().parent, cwd or Path.cwd()):
        top = _git(d, "rev-parse", "--show-toplevel")
        if top is not None and _is_this_project(Path(top)):
            return _git(Path(top), "rev-parse", "HEAD")
    return None


def _is_this_project(top: Path) -> bool:
    """Whether a repository's top directory is a clone of this project."""
    try:
        pyproject = (top / "pyproject.toml").read_text()
    except OSError:
        return False
    named = re.search(r'^name = "hopper_env"$', pyproject, re.MULTILINE) is not None
    return named and (top / "hopper_env" / "Cargo.toml").is_file()


def _git(cwd: Path, *args: str) -> str | None:
    """The output of a git command, or None when git or the repository is missing."""
    try:
        out = subprocess.run(["git", *args], capture_output=True, text=True, timeout=5, cwd=cwd)
    except (OSError, subprocess.SubprocessError):
        return None
    return (out.stdout.strip() or None) if out.returncode == 0 else None
