"""The .pyi stubs of the extension agree with the built module (mypy.stubtest)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import hopper_env


def test_stubtest_agrees_with_the_extension() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "hopper_env._core"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_package_is_typed() -> None:
    root = Path(hopper_env.__file__).parent
    assert (root / "py.typed").exists() and (root / "_core.pyi").exists()
