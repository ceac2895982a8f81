"""The test command's lock (CONTRIBUTING.md, The test lock): it covers everything
scripts/check.sh installs, at versions inside the ranges pyproject.toml declares, and the
check that the installed versions equal it catches a difference."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import tomllib
from packaging.requirements import Requirement

REPO = Path(__file__).resolve().parents[2]
LOCK = REPO / "requirements" / "test-py311.txt"
CHECK = REPO / "scripts" / "check.sh"
LOCK_SH = REPO / "scripts" / "lock.sh"


def _lock_check() -> ModuleType:
    """scripts/lock_check.py, loaded from its file: it is a script, not part of the package."""
    spec = importlib.util.spec_from_file_location("lock_check", REPO / "scripts" / "lock_check.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _pins() -> dict[str, str]:
    pins: dict[str, str] = _lock_check().pins(str(LOCK))
    return pins


def _extras_installed_by_check_sh() -> list[str]:
    """The extras of the package that the lock is compiled for (scripts/lock.sh)."""
    return re.findall(r"--extra (\w+)", LOCK_SH.read_text())


def test_the_lock_pins_every_declared_requirement_inside_its_range() -> None:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    pins = _pins()
    reqs = [Requirement(r) for r in project["dependencies"]]
    for extra in _extras_installed_by_check_sh():
        reqs += [Requirement(r) for r in project["optional-dependencies"][extra]]
    reqs += [
        Requirement(line)
        for line in (REPO / "requirements" / "tools.in").read_text().splitlines()
        if line.strip() and not line.startswith("#")
    ]
    assert len(reqs) > 10
    for req in reqs:
        name = _lock_check().normalize(req.name)
        assert name in pins, f"{req} is installed by the test command but not locked"
        assert req.specifier.contains(pins[name], prereleases=True), f"lock pins {name}=={pins[name]} outside {req}"


def test_the_lock_is_compiled_for_the_extras_check_sh_uses_and_check_sh_installs_only_from_it() -> None:
    extras = set(_extras_installed_by_check_sh())
    assert {"test", "rl", "ray"} <= extras
    header = LOCK.read_text().splitlines()[:3]
    assert any("bash scripts/lock.sh" in line for line in header), "the lock names the command that regenerates it"
    installs = [line for line in CHECK.read_text().splitlines() if "pip install" in line]
    # Every install in the test command is the lock, a pin read from it, or the package without dependencies.
    assert installs, "check.sh installs something"
    for line in installs:
        assert '-r "$lock"' in line or "grep -E '^pip==' \"$lock\"" in line or "--no-deps" in line, line
    assert 'lock_check.py "$lock"' in CHECK.read_text()


def test_the_lock_check_reports_a_package_at_another_version(tmp_path: Path) -> None:
    import numpy

    wrong = tmp_path / "lock.txt"
    wrong.write_text(f"numpy=={numpy.__version__}\npytest==0.0.1\n    # via nothing\n")
    r = subprocess.run([sys.executable, "scripts/lock_check.py", str(wrong)], capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 1
    assert "pytest: locked 0.0.1, installed" in r.stderr
    assert "numpy" not in r.stderr
    right = tmp_path / "ok.txt"
    right.write_text(f"NumPy=={numpy.__version__}\n")
    r = subprocess.run([sys.executable, "scripts/lock_check.py", str(right)], capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 0, r.stderr


def test_the_running_interpreter_holds_the_lock() -> None:
    """The suite runs on the locked tools (check.sh installs them before it runs pytest)."""
    r = subprocess.run([sys.executable, "scripts/lock_check.py", str(LOCK)], capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 0, r.stderr
