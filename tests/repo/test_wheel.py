"""The abi3 wheel stands alone (docs/install.md, The wheel): built by scripts/build_wheel.sh,
installed into a fresh virtual environment whose PATH has no cargo or rustc, one for each
CPython 3.10 and later on the machine, where the README's quick start and `hopper-bench
score` run, and on the locked 3.11 also `hopper-bench reproduce`, giving results/paper/'s
tables bit for bit.
And examples/ci/release.yml builds with the same command and the lock's maturin."""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
LOCK = REPO / "requirements" / "test-py311.txt"
#: The flags of scripts/build_wheel.sh's maturin command, also release.yml's Linux args.
BUILD_FLAGS = "--release --zig --compatibility manylinux_2_28 --auditwheel check"
#: reproduce's outputs that hold only numbers of the runs (the PNGs depend on matplotlib's
#: version, summary.json on the interpreter's).
REPRODUCED = ("table_iv.md", "readings.md", "readings.csv", "readings.json", "stability.md")


def _pinned(name: str) -> str:
    (line,) = [ln for ln in LOCK.read_text().splitlines() if ln.startswith(f"{name}==")]
    return line


def interpreters() -> dict[str, str]:
    """CPython 3.10+ of this machine by minor version: this one and pyenv's."""
    found = {f"{sys.version_info[0]}.{sys.version_info[1]}": sys.executable}
    root = Path(os.environ.get("PYENV_ROOT", Path.home() / ".pyenv")) / "versions"
    for exe in sorted(root.glob("3.*/bin/python3")):
        m = re.fullmatch(r"3\.(\d+)\.\d+", exe.parent.parent.name)
        if m and int(m.group(1)) >= 10:
            found.setdefault(f"3.{m.group(1)}", str(exe))
    return found


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    # The cargo target dir of the checkout is reused: only what changed is rebuilt.
    subprocess.run(["bash", str(REPO / "scripts" / "build_wheel.sh"), str(out)], check=True, cwd=REPO)
    (whl,) = out.glob("*.whl")
    assert re.fullmatch(r"hopper_env-[^-]+-cp310-abi3-manylinux_2_28_x86_64\.whl", whl.name), whl.name
    return whl


def _no_rust_env(venv: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CARGO", "RUSTUP", "VIRTUAL_ENV", "PYTHON"))}
    env["PATH"] = f"{venv / 'bin'}:/usr/bin:/bin"
    assert shutil.which("cargo", path=env["PATH"]) is None and shutil.which("rustc", path=env["PATH"]) is None
    return env


@pytest.mark.parametrize("minor", sorted(interpreters(), key=lambda v: int(v.split(".")[1])))
def test_the_wheel_installs_and_runs_without_rust(minor: str, wheel: Path, tmp_path: Path) -> None:
    python = interpreters()[minor]
    venv = tmp_path / "venv"
    subprocess.run([python, "-m", "venv", str(venv)], check=True)
    env = _no_rust_env(venv)
    vpy = str(venv / "bin" / "python")
    constraints = tmp_path / "constraints.txt"
    # The lock is for 3.11; elsewhere only the pure-Python gymnasium keeps its locked version.
    constraints.write_text(LOCK.read_text() if minor == "3.11" else _pinned("gymnasium") + "\n")
    pip = [vpy, "-m", "pip", "install", "-q", "--only-binary", ":all:", "-c", str(constraints)]
    # The locked Python runs everything, reproduce's plots included; the others are smoke
    # tests (quick start and score), which need no plotting extra.
    full = minor == "3.11"
    subprocess.run([*pip, f"{wheel}[plot]" if full else str(wheel)], check=True, env=env, cwd=tmp_path)
    where = subprocess.run(
        [vpy, "-c", "import hopper_env, hopper_env._core as c; print(hopper_env.__file__); print(c.__file__)"],
        check=True,
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
    ).stdout.split()
    assert all(p.startswith(str(venv)) for p in where), where
    assert where[1].endswith(".abi3.so"), where
    run = {"check": True, "env": env, "cwd": tmp_path, "capture_output": True, "text": True}
    quick = subprocess.run([vpy, str(REPO / "scripts" / "quickstart.py"), str(REPO / "README.md")], **run)
    assert quick.stdout.strip().endswith("quick start: ok")
    bench = str(venv / "bin" / "hopper-bench")
    score = subprocess.run(
        [bench, "score", "--scenario", "vertical_short", "--policy", "oracle", "--max-abs-error-cm", "0.05"], **run
    )
    assert score.stdout.startswith("PASS: oracle (privileged: sees the simulator) on vertical_short"), score.stdout
    if not full:
        return
    subprocess.run([bench, "reproduce", "--out", "paper", "--quiet"], **run)
    got, want = tmp_path / "paper", REPO / "results" / "paper"
    for name in REPRODUCED:
        assert (got / name).read_bytes() == (want / name).read_bytes(), name
    csvs = sorted(p.name for p in (want / "csv").glob("*.csv"))
    assert csvs and sorted(p.name for p in (got / "csv").glob("*.csv")) == csvs
    for name in csvs:
        assert (got / "csv" / name).read_bytes() == (want / "csv" / name).read_bytes(), name


def test_release_workflow_builds_with_the_local_command_and_the_locked_maturin() -> None:
    script = (REPO / "scripts" / "build_wheel.sh").read_text()
    release = (REPO / "examples" / "ci" / "release.yml").read_text()
    assert f'maturin build {BUILD_FLAGS} --out "$out"\n' in script
    linux = re.findall(r"os: (ubuntu[^,]*), target: (\w+), args: \"([^\"]*)\"", release)
    assert sorted(t for _, t, _ in linux) == ["aarch64", "x86_64"]
    assert all(args == f"{BUILD_FLAGS} --out dist" for _, _, args in linux)
    maturin = _pinned("maturin").split("==")[1]
    assert release.count(f'maturin-version: "{maturin}"') == 2
    assert "universal2-apple-darwin" in release and "windows-latest" in release and "command: sdist" in release
    assert "NOT RUN HERE" in release
    assert "scripts/quickstart.py" in release


def test_the_quick_start_is_the_readmes_first_python_block_importing_hopper_env() -> None:
    # A script, not a module of the package: loaded from its file, no sys.path edit.
    spec = importlib.util.spec_from_file_location("quickstart", REPO / "scripts" / "quickstart.py")
    assert spec is not None and spec.loader is not None
    quickstart = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(quickstart)
    code = quickstart.quickstart((REPO / "README.md").read_text())
    assert "gym.make(" in code and "env.step(" in code
    with pytest.raises(ValueError, match="no ```python block"):
        quickstart.quickstart("# x\n```python\nimport numpy\n```\n")
