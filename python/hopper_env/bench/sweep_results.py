"""A sweep's output directory (docs/harness.md, Sweeps): each finished cell written as
it arrives (``cells/``, gathered into ``cells.jsonl`` at the end), resume, and the
summary (bootstrap intervals, markdown, curves).

Everything written is a function of the sweep and the cells' results alone, in the
sweep's canonical cell order: the same bytes whichever engine ran the cells, in
whatever order they finished, in one go or resumed.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import io
import json
import os
import shutil
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hopper_env._core import PLANT_VERSION
from hopper_env.bench.episode import RunResult
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.extras import require
from hopper_env.bench.output import (
    MANIFEST,
    Owner,
    atomic_write,
    path_part,
    read_manifest,
    record,
    resolve_out,
    stale_temp,
    strict_json,
)
from hopper_env.bench.provenance import git_commit, versions
from hopper_env.bench.reports import fmt
from hopper_env.bench.seeds import seeds_text
from hopper_env.bench.stats import CONFIDENCE, METHOD, N_RESAMPLES, bootstrap_ci
from hopper_env.bench.sweep import Cell, Sweep, Value, value_text

SWEEP_FILE = "sweep.json"
CELLS_DIR = "cells"
PLOTS_DIR = "plots"
FILES = frozenset({SWEEP_FILE, "cells.jsonl", "summary.json", "summary.md"})


def cell_path(cell: Cell) -> str:
    return f"{CELLS_DIR}/{path_part(cell.variant.name)}__{path_part(cell.policy)}__seed{cell.seed}.json"


#: Policies given by a model file that may read files beside it (``train.json`` of an
#: SB3 zip): every file of its directory is part of its cells' keys (``tuned:``: the
#: file alone).
MODEL_POLICIES = ("learned:", "sb3:")
#: Directories never part of a key: Python's bytecode caches, which the workers'
#: imports write (a key must not change because the cells ran).
SKIPPED_DIRS = frozenset({"__pycache__"})


def policy_files(spec: str, skip: Path | None = None) -> list[tuple[str, Path]]:
    """The files a policy's cells depend on, each with the name it is keyed by, found by
    path alone: nothing is imported or executed (docs/harness.md, Sweeps).

    ``tuned:PATH``: the file. ``learned:PATH`` and ``sb3:PATH``: every file of the
    model's directory (the ``train.json`` beside it, ...). ``module:attr``: for a
    package, every file under its top-level package's directory; for a top-level
    module ``m.py``, every ``.py`` file of its directory. A baseline: none (its name
    alone keys it). Names are relative to the directory searched, sorted; the directory
    `skip` (the sweep's own output, which its cells fill) is left out."""
    if spec.startswith("tuned:"):
        p = Path(spec.removeprefix("tuned:"))
        return [(p.name, p)]
    for prefix in MODEL_POLICIES:
        if spec.startswith(prefix):
            p = Path(spec.removeprefix(prefix))
            files = _files_in(p.parent, recursive=False) if p.parent.is_dir() else []
            return files if (p.name, p) in files else sorted([*files, (p.name, p)])
    if ":" not in spec:
        return []
    found = find_module(spec.split(":", 1)[0].split(".", 1)[0])
    if found is None:
        return []
    kind, paths = found
    if kind == "module":
        module = paths[0]
        files = [(n, f) for n, f in _files_in(module.parent, recursive=False) if n.endswith(".py")]
        return files if any(f == module for _, f in files) else sorted([*files, (module.name, module)])
    # A package: every file under each of its directories (one, or a namespace
    # package's portions), named from the directory holding it.
    out: list[tuple[str, Path]] = []
    for i, d in enumerate(paths):
        out += [(f"{i}:{d.name}/{n}" if len(paths) > 1 else f"{d.name}/{n}", f) for n, f in _files_in(d, True, skip)]
    return out


def find_module(name: str) -> tuple[str, list[Path]] | None:
    """Where the import system would find the top-level module `name`, found by path
    without importing it: ``("package", [DIR])`` for a package (a directory with an
    ``__init__``), ``("module", [FILE])`` for a module file, ``("package", [DIR, ...])``
    for a namespace package's portions; None when no directory of ``sys.path`` (``""``
    the current directory) or the current directory itself holds it (a built-in
    module, or one a custom finder provides: keyed by its name alone). As the import
    system's path finder: the first entry holding a package or a module wins, in that
    order within an entry; the directories without ``__init__`` are a namespace
    package when no entry holds either."""
    if not name.isidentifier() or name in sys.builtin_module_names:
        return None
    suffixes = importlib.machinery.all_suffixes()
    cwd = os.getcwd()
    # "" is the current directory, a relative entry is relative to it.
    entries = [os.path.normpath(os.path.join(cwd, e)) for e in sys.path]
    portions: list[Path] = []
    for entry in dict.fromkeys([*entries, cwd]):
        d = Path(entry)
        if not d.is_dir():
            continue  # a zip file, or missing
        pkg = d / name
        if pkg.is_dir():
            if any((pkg / f"__init__{s}").is_file() for s in suffixes):
                return ("package", [pkg])
        for s in suffixes:
            if (d / f"{name}{s}").is_file():
                return ("module", [d / f"{name}{s}"])
        if pkg.is_dir():
            portions.append(pkg)
    return ("package", portions) if portions else None


def _files_in(d: Path, recursive: bool, skip: Path | None = None) -> list[tuple[str, Path]]:
    """The regular files of `d` (and with `recursive` of its subdirectories, symlinks
    followed once, bytecode caches and `skip` left out), named relative to `d` with
    ``/``, sorted."""
    out: list[tuple[str, Path]] = []
    seen: set[str] = {os.path.realpath(skip)} if skip is not None else set()
    for root, dirs, names in os.walk(d, followlinks=True):
        real = os.path.realpath(root)
        if real in seen:
            dirs[:] = []
            continue
        seen.add(real)
        dirs[:] = sorted(x for x in dirs if x not in SKIPPED_DIRS) if recursive else []
        rel = Path(root).relative_to(d)
        for n in names:
            f = Path(root) / n
            if f.is_file():
                out.append(((rel / n).as_posix(), f))
    return sorted(out)


def policy_digest(spec: str, skip: Path | None = None) -> str:
    """What a policy is, beyond its name: the digest of the names and bytes of its
    files (``policy_files``); a ``tuned:`` file's is its bytes' sha256, as before; ""
    for a policy without files."""
    files = policy_files(spec, skip)
    if spec.startswith("tuned:"):
        try:
            return hashlib.sha256(files[0][1].read_bytes()).hexdigest()
        except OSError:
            return ""
    if not files:
        return ""
    h = hashlib.sha256()
    for name, f in files:
        try:
            content = hashlib.sha256(f.read_bytes()).hexdigest()
        except OSError as e:
            content = f"unreadable: {e.strerror}"
        h.update(json.dumps([name, content]).encode() + b"\n")
    return h.hexdigest()


def cell_key(cell: Cell, policy_digests: Mapping[str, str]) -> str:
    """A cell's key (docs/harness.md, Sweeps): the digest of its resolved scenario, its
    policy's name and content, its seed and the plant version."""
    parts = [cell.variant.scenario_hash, cell.policy, policy_digests.get(cell.policy, ""), cell.seed, PLANT_VERSION]
    return hashlib.sha256(json.dumps(parts).encode()).hexdigest()[:16]


def cell_record(cell: Cell, r: RunResult, key: str = "") -> dict[str, Any]:
    if r.scenario_hash != cell.variant.scenario_hash:
        raise HarnessError(f"cell {cell.label()}: ran scenario hash {r.scenario_hash}, not the sweep's")
    rec: dict[str, Any] = {
        "key": key,
        "plant_version": PLANT_VERSION,
        "variant": cell.variant.name,
        "base": cell.variant.base,
        "coords": dict(cell.variant.coords),
        "policy": cell.policy,
        "seed": cell.seed,
        "scenario_hash": r.scenario_hash,
        "skip_hops": r.skip_hops,
        "action_mode": r.action_mode,
        "metrics": strict_json(r.metrics),
    }
    if r.model_plant is not None:
        rec["model_plant"] = r.model_plant
    return rec


def _number(v: Any) -> bool:
    return v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))


def _count(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def _whole(rec: Mapping[str, Any], cell: Cell) -> bool:
    """Whether `rec` is a whole record of `cell`, with every field the summary reads of
    the right type: any other parseable record is run again on --resume, not trusted."""
    m = rec.get("metrics")
    return (
        rec.get("scenario_hash") == cell.variant.scenario_hash
        and rec.get("base") == cell.variant.base
        and rec.get("coords") == dict(cell.variant.coords)
        and isinstance(m, dict)
        and all(_number(m.get(k, 0)) and k in m for k in ("tracking_score_cm", "mean_abs_error_cm"))
        and all(_count(m.get(k)) for k in ("falls", "clipped_actions"))
    )


def _dumps(rec: Any) -> str:
    return json.dumps(rec, allow_nan=False, sort_keys=False)


#: A sweep's writer: it refuses an `out` holding anything a sweep did not write.
check_ours = Owner("sweep", FILES, {CELLS_DIR: r".+\.json", PLOTS_DIR: r".+\.png"}, f"{SWEEP_FILE}:digest")


class Store:
    """The output directory of one sweep, under its lock: cells on disk, by key."""

    def __init__(self, out: Path, sweep: Sweep, resume: bool) -> None:
        self.out = resolve_out(out)
        out = self.out
        self.sweep = sweep
        paths = [cell_path(c) for c in sweep.cells]
        if len(set(paths)) != len(paths):
            raise HarnessError("two cells of the sweep map to the same file name; rename a policy or scenario")
        self.done: dict[tuple[str, str, int], dict[str, Any]] = {}
        digests = {p: policy_digest(p, skip=out) for p in dict.fromkeys(c.policy for c in sweep.cells)}
        self.keys = {c.key: cell_key(c, digests) for c in sweep.cells}
        manifest = self._manifest()
        if resume and (out / SWEEP_FILE).exists():
            try:
                old = json.loads((out / SWEEP_FILE).read_text())
            except ValueError:
                old = {}
            if old.get("digest") != sweep.digest:
                raise HarnessError(
                    f"--resume: {out} holds the cells of another sweep (digest {old.get('digest')}, "
                    f"this one {sweep.digest}); drop --resume to start over or choose another --out"
                )
            if read_manifest(out) is None:
                # Written before manifests (accepted by check_ours): its files become listed.
                for p in sorted(q for q in out.rglob("*") if q.is_file() and q.name != MANIFEST):
                    record(out, check_ours.family, str(p.relative_to(out)), p.read_bytes())
            self._load_cells()
        else:
            for p in list(out.iterdir()) if out.is_dir() else []:
                if stale_temp(p.name) in FILES:
                    p.unlink()
            for name in (*FILES, MANIFEST):
                (out / name).unlink(missing_ok=True)
            for d in (CELLS_DIR, PLOTS_DIR):
                shutil.rmtree(out / d, ignore_errors=True)
        self._write(SWEEP_FILE, json.dumps(manifest, indent=2, allow_nan=False) + "\n")

    def _write(self, rel: str, data: str | bytes) -> None:
        """Writes `rel`, listed in the directory's manifest first (bench/output.py, Ownership)."""
        record(self.out, check_ours.family, rel, data)
        atomic_write(self.out / rel, data)

    def _manifest(self) -> dict[str, Any]:
        return {
            "digest": self.sweep.digest,
            "cells": len(self.sweep.cells),
            "sweep": self.sweep.document(),
            "variants": [
                {"name": v.name, "base": v.base, "coords": dict(v.coords), "scenario_hash": v.scenario_hash}
                for v in self.sweep.variants()
            ],
        }

    def _load_cells(self) -> None:
        """The cells of a finished run (``cells.jsonl``) and of an unfinished one
        (``cells/``); a record of another grid or cut short is run again."""
        want = {c.key: c for c in self.sweep.cells}
        found: list[Any] = []
        try:
            found += (self.out / "cells.jsonl").read_text().splitlines()
        except OSError:
            pass
        for c in self.sweep.cells:
            try:
                found.append((self.out / cell_path(c)).read_text())
            except OSError:
                pass
        for text in found:
            try:
                rec = json.loads(text)
                key = (rec["variant"], rec["policy"], rec["seed"])
            except (ValueError, KeyError, TypeError):
                continue
            cell = want.get(key)
            if cell is not None and rec.get("key") == self.keys[key] and _whole(rec, cell):
                self.done[key] = rec

    def missing(self) -> list[Cell]:
        return [c for c in self.sweep.cells if c.key not in self.done]

    def add(self, cell: Cell, r: RunResult) -> None:
        rec = cell_record(cell, r, self.keys[cell.key])
        self._write(cell_path(cell), _dumps(rec) + "\n")
        self.done[cell.key] = rec

    def finish(self) -> dict[str, Any]:
        """Writes cells.jsonl, summary.json, summary.md and the curves; the summary."""
        records = [self.done[c.key] for c in self.sweep.cells]
        self._write("cells.jsonl", "".join(_dumps(r) + "\n" for r in records))
        # cells.jsonl holds them all now (and --resume reads it).
        shutil.rmtree(self.out / CELLS_DIR, ignore_errors=True)
        summary = summarise(self.sweep, records)
        self._write("summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
        self._write("summary.md", summary_md(self.sweep, summary))
        try:
            plots = curves(self.sweep, summary)
        except ImportError:
            plots = {}
        for name, png in plots.items():
            self._write(f"{PLOTS_DIR}/{name}", png)
        return summary


# --- The summary ----------------------------------------------------------------


def summarise(sweep: Sweep, records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The summary: provenance and one row per variant x policy, in cell order."""
    require("sweep's bootstrap intervals need scipy", "ci", "scipy")
    # One row per grid x variant x policy, over that grid's seeds only: a variant x
    # policy that every grid holding it runs over the same seeds is one row, naming no
    # grid; one that grids hold over different seeds has a row per grid, each naming
    # its grid (so no grid's point is read from another grid's seeds).
    by_key = {(r["variant"], r["policy"], r["seed"]): r for r in records}
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for grid, keys in sweep.grid_cells:
        for key in keys:
            groups.setdefault((grid, key[0], key[1]), []).append(by_key[key])
    seed_lists: dict[tuple[str, str], set[tuple[int, ...]]] = {}
    for (_, variant, policy), rs in groups.items():
        seed_lists.setdefault((variant, policy), set()).add(tuple(r["seed"] for r in rs))
    rows = []
    merged: set[tuple[str, str]] = set()
    for (grid, variant, policy), rs in groups.items():
        per_grid = len(seed_lists[(variant, policy)]) > 1
        if not per_grid:
            if (variant, policy) in merged:
                continue  # the same row from another grid, same seeds
            merged.add((variant, policy))
        named = {"grid": grid} if per_grid else {}
        scores = [r["metrics"]["tracking_score_cm"] for r in rs]
        valid = [float(s) for s in scores if s is not None]
        lo, hi = bootstrap_ci(valid, sweep.bootstrap_seed)
        abs_err = [r["metrics"]["mean_abs_error_cm"] for r in rs if r["metrics"]["mean_abs_error_cm"] is not None]
        rows.append(
            named
            | {
                "base": rs[0]["base"],
                "variant": variant,
                "coords": rs[0]["coords"],
                "policy": policy,
                "seeds": [r["seed"] for r in rs],
                "tracking_score_cm": float(np.mean(valid)) if valid else None,
                "ci95_low_cm": lo,
                "ci95_high_cm": hi,
                "mean_abs_error_cm": float(np.mean(abs_err)) if abs_err else None,
                "falls": sum(int(r["metrics"]["falls"]) for r in rs),
                "clipped_actions": sum(int(r["metrics"]["clipped_actions"]) for r in rs),
            }
        )
    return {
        "format": "hopper_env.sweep_summary/1",
        "sweep": sweep.name,
        "digest": sweep.digest,
        "cells": len(records),
        "git_commit": git_commit(),
        "versions": versions("numpy", "scipy", "gymnasium"),
        "seeds": {g.name: list(g.seeds) for g in sweep.grids},
        "model_knows_plant": sweep.model_knows_plant,
        "bootstrap": {
            "statistic": "mean tracking_score_cm over the seeds",
            "method": METHOD,
            "confidence": CONFIDENCE,
            "n_resamples": N_RESAMPLES,
            "seed": sweep.bootstrap_seed,
        },
        "points": [{"grid": g, "base": b, "axis": a, "value": v, "variant": n} for g, b, a, v, n in sweep.points],
        "rows": strict_json(rows),
    }


def _cell_text(row: Mapping[str, Any]) -> str:
    s = fmt(row["tracking_score_cm"])
    if row["ci95_low_cm"] is not None:
        s += f" [{fmt(row['ci95_low_cm'])}, {fmt(row['ci95_high_cm'])}]"
    if row["falls"]:
        s += f" ({row['falls']} fell)"
    return s


def _axes(sweep: Sweep) -> dict[tuple[str, str, str], list[tuple[Value, str]]]:
    """(grid, base, axis) -> [(value, variant)] in the sweep's value order."""
    out: dict[tuple[str, str, str], list[tuple[Value, str]]] = {}
    for g, b, a, v, n in sweep.points:
        out.setdefault((g, b, a), []).append((v, n))
    return out


def _axis_unit(sweep: Sweep, path: str) -> str:
    if path == "noise":
        return " (x its base levels)"
    scaled = any(a.scale for g in sweep.grids for a in g.axes if a.path == path)
    return " (x nominal)" if scaled else ""


def _rows_of(summary: Mapping[str, Any], grid: str) -> dict[tuple[str, str], Mapping[str, Any]]:
    """Grid `grid`'s rows by (variant, policy): the rows naming it (of a variant x policy
    that grids hold over different seeds), else the rows naming no grid."""
    rows = summary["rows"]
    by = {(r["variant"], r["policy"]): r for r in rows if "grid" not in r}
    by.update({(r["variant"], r["policy"]): r for r in rows if r.get("grid") == grid})
    return by


def summary_md(sweep: Sweep, summary: Mapping[str, Any]) -> str:
    b = summary["bootstrap"]
    v = summary["versions"]
    out = [
        f"# Sweep `{sweep.name}`",
        "",
        *([sweep.description, ""] if sweep.description else []),
        "Mean tracking score (cm, docs/ci.md, Tracking score) over the seeds of each variant x policy, "
        f"with its {round(100 * b['confidence'])} % {b['method']} bootstrap interval in brackets "
        f"(scipy.stats.bootstrap, {b['n_resamples']} resamples, seed {b['seed']}); "
        '"fell" counts the seeds whose episode ended in a fall.',
        "",
        f"Cells: {summary['cells']}; seeds: "
        + "; ".join(f"{g} {seeds_text(s)}" for g, s in summary["seeds"].items())
        + f"; models told the plant: {'yes' if sweep.model_knows_plant else 'no'}; digest `{sweep.digest}`; "
        f"hopper_env {v['hopper_env']} (plant version {v['plant_version']}), numpy {v['numpy']}, "
        f"scipy {v['scipy']}, Python {v['python']}; commit `{summary['git_commit']}`.",
        "",
    ]
    for (g, base, axis), pts in _axes(sweep).items():
        by = _rows_of(summary, g)
        policies = list(dict.fromkeys(p for (var, p) in by if var in {n for _, n in pts}))
        out += [f"## {_panel(g, base)}: {axis}{_axis_unit(sweep, axis)}", ""]
        out.append("| policy | " + " | ".join(value_text(val) for val, _ in pts) + " |")
        out.append("|---" * (len(pts) + 1) + "|")
        for pol in policies:
            out.append(
                f"| {pol} | " + " | ".join(_cell_text(by[(n, pol)]) if (n, pol) in by else "–" for _, n in pts) + " |"
            )
        out.append("")
    out += [
        "## All rows",
        "",
        "| variant | policy | seeds | tracking score (cm) | 95 % interval | mean abs (cm) | falls | clipped |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in summary["rows"]:
        ci = "–" if r["ci95_low_cm"] is None else f"[{fmt(r['ci95_low_cm'])}, {fmt(r['ci95_high_cm'])}]"
        variant = f"{r['variant']} ({r['grid']})" if "grid" in r else r["variant"]
        out.append(
            f"| {variant} | {r['policy']} | {len(r['seeds'])} | {fmt(r['tracking_score_cm'])} | {ci} "
            f"| {fmt(r['mean_abs_error_cm'])} | {r['falls']} | {r['clipped_actions']} |"
        )
    return "\n".join(out) + "\n"


def _panel(grid: str, base: str) -> str:
    return base if grid == base else f"{base} ({grid})"


def curves(sweep: Sweep, summary: Mapping[str, Any]) -> dict[str, bytes]:
    """One PNG per axis path: tracking score against the axis value, one panel per
    (grid, base scenario), one line per policy with its bootstrap band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by = {(r["variant"], r["policy"]): r for r in summary["rows"]}
    panels: dict[str, list[tuple[str, str, list[tuple[Value, str]]]]] = {}
    numeric = {a.path for g in sweep.grids for a in g.axes if a.numeric}
    for (g, base, axis), pts in _axes(sweep).items():
        if axis in numeric:  # an option's values (strings, bools) are in the tables only
            panels.setdefault(axis, []).append((g, base, pts))
    out: dict[str, bytes] = {}
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    every = list(dict.fromkeys(p for (_, p) in by))
    for axis, ps in panels.items():
        fig, axs = plt.subplots(1, len(ps), figsize=(5.2 * len(ps), 4.6), dpi=100, squeeze=False)
        handles: dict[str, Any] = {}
        for ax, (g, base, pts) in zip(axs[0], ps):
            by = _rows_of(summary, g)
            names = {n for _, n in pts}
            policies = list(dict.fromkeys(p for (var, p) in by if var in names))
            positive = True
            for pol in policies:
                found = [(val, by.get((n, pol))) for val, n in pts]
                order = sorted(
                    ((val, r) for val, r in found if r is not None and r["tracking_score_cm"] is not None),
                    key=lambda t: float(t[0]),
                )
                if not order:
                    continue
                x = [val for val, _ in order]
                y = [r["tracking_score_cm"] for _, r in order]
                positive = positive and all(v > 0 for v in y)
                # One colour per policy across the panels (and the files).
                colour = colours[every.index(pol) % len(colours)]
                (line,) = ax.plot(x, y, marker="o", ms=3, label=pol, color=colour)
                handles.setdefault(pol, line)
                lo = [r["ci95_low_cm"] for _, r in order]
                hi = [r["ci95_high_cm"] for _, r in order]
                if all(v is not None for v in lo + hi):
                    ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2, lw=0)
                fell = [(val, r["tracking_score_cm"]) for val, r in order if r["falls"]]
                if fell:
                    ax.plot(*zip(*fell), ls="none", marker="x", ms=7, color=line.get_color())
            if positive:
                ax.set_yscale("log")
            ax.set_xlabel(f"{axis}{_axis_unit(sweep, axis)}")
            ax.set_ylabel("mean tracking score (cm)")
            ax.set_title(_panel(g, base), fontsize=10)
            ax.grid(True, which="both", alpha=0.3)
        fig.suptitle(f"{sweep.name}: {axis} (x: a seed fell; bands: 95 % bootstrap over seeds)", fontsize=11)
        ncol = min(len(handles), 3)
        fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=ncol, fontsize=7, frameon=False)
        lines = -(-len(handles) // max(ncol, 1))
        fig.tight_layout(rect=(0, 0.045 * lines + 0.02, 1, 1))
        buf = io.BytesIO()
        fig.savefig(buf, format="png", metadata={"Software": None})
        plt.close(fig)
        out[f"{path_part(axis)}.png"] = buf.getvalue()
    return out
