"""Prints the module graph of the workspace's crates and fails on an import cycle.

Usage: python3 scripts/module_cycles.py [--top] [CRATE_SRC ...]
(default: hopper_env/src baselines/src python/src; --top folds submodules into their
top-level module). An edge a -> b is a `crate::b` / `super::` / `$crate::b` path in a's
code (comments and `#[cfg(test)]` modules left out), a `child::` path to a child
module, or, for the crate root, its own code using a name that it re-exports from b
(the `pub use` itself is not an edge). A text scan, not a compiler: it reads paths, so a
name brought in by a glob re-export would be missed (the crates have none).
Exit 1 when a cycle exists (graphlib names one), 0 otherwise.
"""

from __future__ import annotations

import graphlib
import pathlib
import re
import sys

USE_GROUP = re.compile(r"(\$?crate|super)::\{([^;]*?)\};", re.S)
PATH = re.compile(r"(\$?crate|super)((?:::\w+)+)")
TEST_MOD = re.compile(r"\s*(pub\s+)?mod\s+\w+\s*\{")
MOD_DECL = re.compile(r"(pub\s+)?mod \w+;")


def module_name(src: pathlib.Path, path: pathlib.Path) -> str:
    parts = list(path.relative_to(src).with_suffix("").parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return "::".join(parts) or "crate"


def code_of(path: pathlib.Path) -> str:
    """The file without `#[cfg(test)]` modules, string contents and `//` comments."""
    lines, out, i = path.read_text().splitlines(), [], 0
    while i < len(lines):
        if lines[i].strip() == "#[cfg(test)]" and i + 1 < len(lines) and TEST_MOD.match(lines[i + 1]):
            depth, j = 0, i + 1
            while True:
                depth += lines[j].count("{") - lines[j].count("}")
                if depth <= 0:
                    break
                j += 1
            i = j + 1
            continue
        out.append(lines[i])
        i += 1
    text = re.sub(r'"(\\.|[^"\\])*"', '""', "\n".join(out))
    return "\n".join(line.split("//")[0] for line in text.splitlines())


def group_paths(prefix: list[str], body: str) -> list[list[str]]:
    """The paths of the items of a `use prefix::{...}` group (top level of the braces)."""
    items, depth, cur = [], 0, ""
    for ch in body:
        depth += (ch == "{") - (ch == "}")
        if ch == "," and depth == 0:
            items.append(cur.strip())
            cur = ""
        else:
            cur += ch
    items.append(cur.strip())
    return [prefix + (it.split("{")[0].strip(":").split("::")) for it in items if it]


def graph(src: pathlib.Path) -> dict[str, set[str]]:
    files = {module_name(src, p): p for p in sorted(src.rglob("*.rs"))}
    mods = set(files)

    def resolve(parts: list[str]) -> str:
        """The longest prefix of `parts` that is a module; the root if none is."""
        best = "crate"
        for k in range(1, len(parts) + 1):
            if "::".join(parts[:k]) in mods:
                best = "::".join(parts[:k])
        return best

    edges: dict[str, set[str]] = {m: set() for m in mods}
    for m, path in files.items():
        code = code_of(path)
        parent = m.rsplit("::", 1)[0].split("::") if "::" in m else []
        paths = []
        for g in USE_GROUP.finditer(code):
            paths += group_paths([] if "crate" in g.group(1) else parent, g.group(2))
        for g in PATH.finditer(code):
            paths.append(([] if "crate" in g.group(1) else parent) + g.group(2).strip(":").split("::"))
        edges[m] |= {resolve(p) for p in paths} - {m}
        if m == "crate":
            continue
        body = MOD_DECL.sub("", code)
        for c in mods:
            if c.startswith(m + "::") and c.count("::") == m.count("::") + 1:
                if re.search(r"(?<![\w:])" + c.rsplit("::", 1)[1] + "::", body):
                    edges[m].add(c)
    if "crate" in files:
        root = code_of(files["crate"])
        body = MOD_DECL.sub("", re.sub(r"pub use [^;]*;", "", root))
        for g in re.finditer(r"pub use (\w+)::(\{[^;]*\}|\w+);", root, re.S):
            if g.group(1) in mods and any(re.search(rf"\b{n}\b", body) for n in re.findall(r"\w+", g.group(2))):
                edges["crate"].add(g.group(1))
        edges["crate"] |= {s for s in mods - {"crate"} if re.search(rf"\b{s}::", body)}
    return edges


def main(argv: list[str]) -> int:
    top = "--top" in argv
    srcs = [a for a in argv if not a.startswith("--")] or ["hopper_env/src", "baselines/src", "python/src"]
    status = 0
    for src in srcs:
        edges = graph(pathlib.Path(src))
        if top:
            folded: dict[str, set[str]] = {}
            for m, deps in edges.items():
                h = m.split("::")[0]
                folded.setdefault(h, set()).update(d.split("::")[0] for d in deps)
                folded[h].discard(h)
            edges = folded
        print(f"== {src}")
        for m in sorted(edges):
            print(f"{m:22s} -> {', '.join(sorted(edges[m])) or '-'}")
        try:
            tuple(graphlib.TopologicalSorter(edges).static_order())
            print("no cycle")
        except graphlib.CycleError as e:
            print("CYCLE:", " -> ".join(e.args[1]))
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
