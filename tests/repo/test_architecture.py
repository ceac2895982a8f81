"""The Python package's shape (docs/harness.md, Modules): its import graph has
no cycle, ``bench/cli.py`` only declares and dispatches the commands, and no function
is over 100 lines. Read with the stdlib ``ast`` module; nothing is imported."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "python" / "hopper_env"
#: Most lines of bench/cli.py: the parser entries and the dispatch, no command's body.
CLI_MAX_LINES = 250
#: Most lines of any function or method in the package.
FUNCTION_MAX_LINES = 100


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    """Every module of the package by dotted name (``.pyi``: the native ``_core``)."""
    found = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    for p in PACKAGE.rglob("*.pyi"):
        found.setdefault(module_name(p), p)
    return found


def imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The package's modules that `name` imports, at module level or in a function.
    ``from a import b`` is an import of ``a.b`` when that is a module, else of ``a``."""
    package = name if path.stem == "__init__" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name in known}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            subs = {f"{source}.{a.name}" for a in node.names} & known
            out |= subs
            if source in known and len(subs) < len(node.names):
                out.add(source)
    out.discard(name)
    return out


def import_graph() -> dict[str, set[str]]:
    mods = modules()
    return {name: imports(name, path, set(mods)) for name, path in mods.items() if path.suffix == ".py"}


def find_cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle of `graph` (its modules in order, the first repeated at the
    end), or [] when there is none: a depth-first search for a back edge."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(m: str) -> list[str]:
        state[m] = 1
        path.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                return path[path.index(n) :] + [n]
            if n not in state:
                found = visit(n)
                if found:
                    return found
        path.pop()
        state[m] = 2
        return []

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return []


def test_the_checker_finds_a_cycle_and_sees_function_level_imports() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) == []
    graph = import_graph()
    # engine.py imports engine_ray inside iter_engine, and the env `_core` by `from . import`.
    assert "hopper_env.bench.engine_ray" in graph["hopper_env.bench.engine"]
    assert "hopper_env._core" in graph["hopper_env.env"] and "hopper_env" not in graph["hopper_env.env"]


def test_the_package_has_no_import_cycle() -> None:
    cycle = find_cycle(import_graph())
    assert not cycle, "import cycle: " + " -> ".join(cycle)


def test_cli_only_declares_and_dispatches() -> None:
    lines = len((PACKAGE / "bench" / "cli.py").read_text().splitlines())
    assert lines < CLI_MAX_LINES, f"bench/cli.py has {lines} lines; a command's body goes in bench/commands/"
    names = {p.stem for p in (PACKAGE / "bench" / "commands").glob("*.py")}
    assert {"run", "sweep", "reproduce", "score", "tune", "leaderboard", "train", "compare"} <= names


def test_no_function_is_over_100_lines() -> None:
    long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = (node.end_lineno or node.lineno) - node.lineno + 1
                if n > FUNCTION_MAX_LINES:
                    long.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name} ({n} lines)")
    assert not long, "split these: " + "; ".join(long)


# The Rust side: the three crates' module graphs (scripts/module_cycles.py) and their
# library functions' lengths (docs/harness.md, Modules; CONTRIBUTING.md, Rules).
REPO = Path(__file__).resolve().parents[2]
RUST_SOURCES = ("hopper_env/src", "baselines/src", "python/src")
#: DOP853's unrolled tableau stages are one function by nature (docs/integrator.md).
RUST_LONG_ALLOWED = {("hopper_env/src/integrator/dop853.rs", "trial")}
RUST_FN = re.compile(r"^\s*(?:pub(?:\([\w:]+\))?\s+)?(?:const\s+)?fn\s+(\w+)")


def rust_function_lengths(path: Path) -> dict[str, int]:
    """Lines of each function before the file's `#[cfg(test)]` module, by brace depth."""
    text = path.read_text().split("#[cfg(test)]")[0]
    lines = text.splitlines()
    out: dict[str, int] = {}
    i = 0
    while i < len(lines):
        m = RUST_FN.match(lines[i])
        if not m:
            i += 1
            continue
        depth, j, opened = 0, i, False
        while j < len(lines):
            code = lines[j].split("//")[0]
            depth += code.count("{") - code.count("}")
            opened = opened or "{" in code
            if opened and depth <= 0 or (not opened and code.rstrip().endswith(";")):
                break
            j += 1
        out[m.group(1)] = max(out.get(m.group(1), 0), j - i + 1)
        i = j + 1
    return out


def test_the_rust_crates_have_no_module_cycle() -> None:
    r = subprocess.run([sys.executable, "scripts/module_cycles.py"], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_cycle_checker_finds_a_cycle(tmp_path: Path) -> None:
    (tmp_path / "lib.rs").write_text("mod a;\nmod b;\n")
    (tmp_path / "a.rs").write_text("use crate::b::B;\npub struct A;\n")
    (tmp_path / "b.rs").write_text("use crate::a::A;\npub struct B;\n")
    r = subprocess.run(
        [sys.executable, "scripts/module_cycles.py", str(tmp_path)], cwd=REPO, capture_output=True, text=True
    )
    assert r.returncode == 1, r.stdout + r.stderr


def test_no_rust_library_function_is_over_100_lines() -> None:
    long = []
    for src in RUST_SOURCES:
        for path in sorted((REPO / src).rglob("*.rs")):
            rel = str(path.relative_to(REPO))
            for name, n in rust_function_lengths(path).items():
                if n > FUNCTION_MAX_LINES and (rel, name) not in RUST_LONG_ALLOWED:
                    long.append(f"{rel}::{name} ({n} lines)")
    assert not long, long


def test_the_rust_length_scan_measures_a_function(tmp_path: Path) -> None:
    p = tmp_path / "probe.rs"
    p.write_text("pub fn f() {\n" + "    let x = 1;\n" * 120 + "}\nfn g() {}\n")
    assert rust_function_lengths(p) == {"f": 122, "g": 1}
