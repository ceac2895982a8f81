"""``hopper-bench zoo``: every hyperparameter file x training seeds, each pair one
independent ``train`` run (on this machine or as Ray tasks), then one report over
training seeds (docs/harness.md, Zoo).

A run trains in a temporary directory of the process that runs it and hands back its
files, which the driver writes into ``OUT/<config>/seed_<n>/`` (``train.json`` last, so
a run killed while being written is not taken as finished). ``train.json`` records the
run's key, a hash of everything that decides the run; ``--resume`` skips the runs whose
key is already there. The report scores every kept actor with the harness on the
leaderboard's scenarios and held-out seeds, beside the normalized score's anchors.
"""

from __future__ import annotations

import concurrent.futures
import csv
import dataclasses
import hashlib
import io
import json
import math
import multiprocessing
import os
import re
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hopper_env.bench import leaderboard as lb
from hopper_env.bench import train
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.output import Owner, stale_temp, write_listed
from hopper_env.bench.reports import fmt
from hopper_env.bench.seeds import seeds_text
from hopper_env.bench.stats import t_interval

#: Training seeds of a zoo run by default: env i of a run gets seed + i, so with up to
#: 100 sub-environments no two runs share an environment seed.
DEFAULT_SEEDS = (100, 200, 300)
DEFAULT_CONFIG_DIR = Path("configs") / "rl"
#: What the report writes into ``--out`` beside the run directories.
FILES = ("zoo.md", "zoo.json", "zoo.png")
#: Sample efficiency: the first evaluation at or under these multiples of the oracle's
#: score on `EFFICIENCY_SCENARIO` (on the evaluation seeds, from the learning curve).
THRESHOLDS = (1.5, 1.1)
EFFICIENCY_SCENARIO = "random_targets"
#: The files a run leaves in its directory; ``train.json`` is written last.
RUN_FILES = ("actor.npz", "model.zip", "learning_curve.csv", "learning_curve.png", "train.json")
#: A hyperparameter file's stem names its directory in ``--out``: a plain name, no
#: leading dot (so never ``..``), and not one of the report's files.
STEM = re.compile(r"[A-Za-z0-9_+=-][A-Za-z0-9._+=-]*")
#: A run's directory under its config's.
SEED_DIR = re.compile(r"seed_\d+")
FAMILY = "zoo"


class _ZooOwner(Owner):
    """``zoo --out``'s writer (bench/output.py, Ownership): every file listed in the
    manifest; a directory written before manifests (``results/learned/zoo/``) is
    accepted when it holds only the report's files and ``<config>/seed_<n>/`` run
    directories of `RUN_FILES`, each with a ``train.json`` of a zoo run (``run_key``),
    and the report's files only beside a ``zoo.json`` of the zoo's format."""

    def _legacy(self, out: Path) -> None:
        for p in sorted(out.rglob("*")):
            rel = p.relative_to(out)
            if not _legacy_name(p, len(rel.parts)):
                raise HarnessError(
                    f"--out {out} holds '{rel}', which hopper-bench zoo did not write; choose a new or empty directory"
                )
        for d in sorted(out.glob("*/seed_*")):
            try:
                doc = json.loads((d / "train.json").read_text())
                ok = isinstance(doc, dict) and "run_key" in doc
            except (OSError, ValueError):
                ok = False
            if not ok:
                first = next((str(q.relative_to(out)) for q in sorted(d.iterdir())), str(d.relative_to(out)))
                raise HarnessError(
                    f"--out {out} holds '{first}' but no manifest and no zoo run's train.json beside it, "
                    "so hopper-bench did not write it; choose a new or empty directory"
                )
        report = [n for n in FILES if (out / n).exists()]
        if report:
            try:
                doc = json.loads((out / "zoo.json").read_text())
                ok = isinstance(doc, dict) and doc.get("format") == "hopper_env.zoo/1"
            except (OSError, ValueError):
                ok = False
            if not ok:
                raise HarnessError(
                    f"--out {out} holds '{report[0]}' but no manifest and no hopper-bench zoo.json, so "
                    "hopper-bench did not write it; choose a new or empty directory"
                )


def _legacy_name(p: Path, depth: int) -> bool:
    if p.is_symlink():
        return False
    if depth == 1:
        return (p.is_dir() and STEM.fullmatch(p.name) is not None) or (
            p.is_file() and (p.name in FILES or stale_temp(p.name) in FILES)
        )
    if depth == 2:
        return p.is_dir() and SEED_DIR.fullmatch(p.name) is not None
    return depth == 3 and p.is_file() and (p.name in RUN_FILES or stale_temp(p.name) in RUN_FILES)


OWNER = _ZooOwner(FAMILY, FILES, {}, "zoo.json:configs")


@dataclasses.dataclass(frozen=True)
class Run:
    """One (hyperparameter file, training seed): `fields` are the TrainConfig fields
    the file and the command's overrides give; `config` is the file's stem."""

    config: str
    path: str
    fields: Mapping[str, Any]
    seed: int

    def key(self) -> str:
        doc = {"fields": dict(self.fields), "seed": self.seed, "train_format": "hopper_env.train/1"}
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()

    def directory(self, out: Path) -> Path:
        return out / self.config / f"seed_{self.seed}"

    def label(self) -> str:
        return f"{self.config} seed {self.seed}"


def config_paths(given: Sequence[str] | None) -> list[Path]:
    """The hyperparameter files: those given, else every ``configs/rl/*.json``."""
    if given:
        return [Path(p) for p in dict.fromkeys(given)]
    found = sorted(DEFAULT_CONFIG_DIR.glob("*.json"))
    if not found:
        raise HarnessError(f"zoo found no hyperparameter file in {DEFAULT_CONFIG_DIR}/; give --config FILE")
    return found


def plan(
    paths: Sequence[Path], seeds: Sequence[int], overrides: Mapping[str, Any], hyper: Mapping[str, Any]
) -> list[Run]:
    """Every (file, seed) run, checked as ``train`` checks its flags before anything
    trains; `overrides` (``--timesteps`` and the like) replace the files' values and
    `hyper` (``--hyper``) is merged into each file's hyperparameters."""
    stems = [p.stem for p in paths]
    bad = next((s for s in stems if STEM.fullmatch(s) is None or s in FILES), None)
    if bad is not None:
        raise HarnessError(
            f"--config: a hyperparameter file's stem names its directory in --out, and '{bad}' is not a plain "
            "name ([A-Za-z0-9._+=-], no leading dot, not a report file's); rename the file"
        )
    twice = next((s for s in stems if stems.count(s) > 1), None)
    if twice is not None:
        raise HarnessError(f"two --config files are both named '{twice}'; the zoo keys runs by file name")
    if not seeds or len(set(seeds)) != len(seeds):
        raise HarnessError("--seeds must list at least one training seed, none twice")
    runs = []
    for p in paths:
        fields = {**train.load_config(p), **overrides}
        fields["overrides"] = {**fields.get("overrides", {}), **hyper}
        fields["eval_every"] = fields.get("eval_every") or max(int(fields["timesteps"]) // 10, 1)
        for s in seeds:
            run = Run(p.stem, str(p), fields, int(s))
            train.check(_config(run, Path(".")))
            runs.append(run)
    return runs


def _config(run: Run, out: Path) -> train.TrainConfig:
    return train.TrainConfig(
        **dict(run.fields), seed=run.seed, out=out, progress=False, config=run.path, run_key=run.key()
    )


def finished(run: Run, out: Path) -> bool:
    """Whether `run`'s directory holds a finished run of the same key."""
    d = run.directory(out)
    try:
        doc = json.loads((d / "train.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and doc.get("run_key") == run.key() and (d / "actor.npz").is_file()


def train_run(run: Run) -> dict[str, bytes]:
    """Trains `run` in a temporary directory and returns its files (the body of a task:
    a Ray worker need not see the driver's disk)."""
    with tempfile.TemporaryDirectory(prefix="hopper-zoo-") as tmp:
        train.train(_config(run, Path(tmp)))
        return {name: (Path(tmp) / name).read_bytes() for name in RUN_FILES if (Path(tmp) / name).exists()}


def write_run(run: Run, out: Path, files: Mapping[str, bytes]) -> None:
    """Writes a run's files into its directory, each listed in ``--out``'s manifest first."""
    rel = run.directory(Path("."))
    for name in RUN_FILES:
        if name in files:
            write_listed(out, FAMILY, (rel / name).as_posix(), files[name])


def execute(
    runs: Sequence[Run],
    out: Path,
    engine: str,
    workers: int | None,
    address: str | None,
    report: Callable[[Run, float], None],
) -> None:
    """Trains `runs` on `engine`, writing each as it finishes; a failed run is named
    once all the others have ended."""
    failed: list[str] = []
    t0 = time.monotonic()
    for run, files in _engine(engine, runs, workers, address, failed):
        write_run(run, out, files)
        report(run, time.monotonic() - t0)
    if failed:
        raise HarnessError(f"{len(failed)} zoo run(s) failed: " + "; ".join(failed))


def _engine(
    engine: str, runs: Sequence[Run], workers: int | None, address: str | None, failed: list[str]
) -> Iterator[tuple[Run, dict[str, bytes]]]:
    if engine == "ray":
        yield from _ray(runs, workers, address, failed)
        return
    if address is not None:
        raise HarnessError("--address is for --engine ray")
    n = min(workers or os.cpu_count() or 1, len(runs))
    if n <= 1:
        for run in runs:
            try:
                yield run, train_run(run)
            except HarnessError as e:
                failed.append(f"{run.label()}: {e}")
        return
    # Spawned, not forked: torch and SB3 hold threads and locks a fork would copy.
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(n, mp_context=ctx) as pool:
        futures = {pool.submit(train_run, run): run for run in runs}
        try:
            for fut in concurrent.futures.as_completed(futures):
                run = futures[fut]
                try:
                    yield run, fut.result()
                except Exception as e:  # a run's own failure, reported by name
                    failed.append(f"{run.label()}: {type(e).__name__}: {e}")
        finally:
            for fut in futures:
                fut.cancel()


def _ray(
    runs: Sequence[Run], workers: int | None, address: str | None, failed: list[str]
) -> Iterator[tuple[Run, dict[str, bytes]]]:
    from hopper_env.bench import engine_ray

    with engine_ray.session(address, workers) as ray:
        remote = ray.remote(num_cpus=1, max_retries=engine_ray.RETRIES, retry_exceptions=True)(train_run)
        refs = {remote.options(name=run.label()).remote(run): run for run in runs}
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1, timeout=0.5)
                for ref in done:
                    try:
                        files = ray.get(ref)
                    except ray.exceptions.RayError as e:
                        failed.append(f"{refs[ref].label()}: {engine_ray._reason(e)}")
                        continue
                    yield refs[ref], files
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)


# --- The report ---------------------------------------------------------------------


def read_curve(path: Path) -> list[dict[str, float]]:
    """A run's learning curve; a HarnessError naming the file when it is unreadable or
    lacks a column the report reads."""
    try:
        with open(path, newline="") as f:
            rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
    except (OSError, ValueError, TypeError, UnicodeDecodeError) as e:
        raise HarnessError(f"{path}: not a learning curve of hopper-bench train ({type(e).__name__}: {e})") from None
    for col in ("timesteps", "wall_s", "mean_cm"):
        if any(col not in r for r in rows):
            raise HarnessError(f"{path}: column '{col}' is missing")
    return rows


#: What the report reads of a run's ``train.json``: dotted field -> its JSON kind.
RECORD_FIELDS = {
    "algorithm": "string",
    "env.action_mode": "string",
    "timesteps": "integer",
    "eval_seeds": "list of integers",
    "wall_time_s": "number",
    "steps_per_s": "number",
    "kept.timesteps": "integer",
}


def _of_kind(v: Any, kind: str) -> bool:
    if kind == "string":
        return isinstance(v, str)
    if kind == "list of integers":
        return isinstance(v, list) and bool(v) and all(_of_kind(x, "integer") for x in v)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    return isinstance(v, int) if kind == "integer" else math.isfinite(v)


def read_record(run: Run, out: Path) -> dict[str, Any]:
    """`run`'s ``train.json`` in `out`, read as strict JSON with every field the report
    reads checked; a HarnessError naming the file and the field otherwise (a
    hand-edited or truncated record of a finished run)."""
    from hopper_env import strict_json

    path = run.directory(out) / "train.json"
    try:
        doc = strict_json.load_file(path, "train record")
    except ValueError as e:
        raise HarnessError(str(e)) from None
    if not isinstance(doc, dict):
        raise HarnessError(f"{path}: must hold a JSON object")
    for field, kind in RECORD_FIELDS.items():
        v: Any = doc
        for part in field.split("."):
            v = v.get(part) if isinstance(v, dict) else None
        if v is None:
            raise HarnessError(f"{path}: field '{field}' is missing; rerun the run (delete its directory)")
        if not _of_kind(v, kind):
            raise HarnessError(f"{path}: field '{field}' must be a {kind}, got {json.dumps(v)[:80]}")
    return doc


def reach(curve: Sequence[Mapping[str, float]], limit: float) -> tuple[float, float] | None:
    """(hops, wall s) of the first evaluation at or under `limit` on the efficiency
    scenario, or None."""
    col = f"{EFFICIENCY_SCENARIO}_cm"
    for row in curve:
        if col in row and row[col] <= limit:
            return row["timesteps"], row["wall_s"]
    return None


def eval_seeds_of(run: Run, out: Path) -> tuple[int, ...]:
    """The evaluation seeds `run`'s learning curve was measured on (its train.json)."""
    return tuple(read_record(run, out)["eval_seeds"])


def summarize(
    runs: Sequence[Run],
    out: Path,
    held_out: Mapping[str, Mapping[str, Any]],
    anchors: Mapping[str, Any],
    reference: Mapping[tuple[int, ...], float],
) -> dict[str, Any]:
    """The zoo document: per config, each seed's training record and held-out scores,
    their mean and t-interval over training seeds, sample efficiency (against
    `reference`: the upper anchor's `EFFICIENCY_SCENARIO` score by evaluation seeds)
    and curves."""
    configs: dict[str, dict[str, Any]] = {}
    for run in runs:
        d = run.directory(out)
        doc = read_record(run, out)
        curve = read_curve(d / "learning_curve.csv")
        oracle = reference.get(tuple(doc["eval_seeds"]))
        eff = {f"{k:g}x": (reach(curve, k * oracle) if oracle is not None else None) for k in THRESHOLDS}
        c = configs.setdefault(
            run.config,
            {
                "file": run.path,
                "algorithm": doc["algorithm"],
                "action": doc["env"]["action_mode"],
                "timesteps": doc["timesteps"],
                "seeds": [],
            },
        )
        c["seeds"].append(
            {
                "seed": run.seed,
                "dir": d.as_posix(),
                "held_out": held_out[run.label()],
                "wall_time_s": doc["wall_time_s"],
                "steps_per_s": doc["steps_per_s"],
                "kept_timesteps": doc["kept"]["timesteps"],
                "efficiency": {k: (None if v is None else {"hops": v[0], "wall_s": v[1]}) for k, v in eff.items()},
                "curve": [{"timesteps": r["timesteps"], "mean_cm": r["mean_cm"]} for r in curve],
            }
        )
    for c in configs.values():
        for key in ("overall_score_cm", "normalized_mean"):
            vals = [s["held_out"][key] for s in c["seeds"]]
            ok = [v for v in vals if v is not None]
            lo, hi = t_interval(ok) if len(ok) == len(vals) else (None, None)
            c[key] = {"mean": float(np.mean(ok)) if len(ok) == len(vals) else None, "ci95": [lo, hi]}
        c["falls"] = sum(s["held_out"]["falls"] for s in c["seeds"])
        c["wall_time_s"] = float(np.mean([s["wall_time_s"] for s in c["seeds"]]))
        c["efficiency"] = {}
        for k in (f"{t:g}x" for t in THRESHOLDS):
            hit = [s["efficiency"][k] for s in c["seeds"] if s["efficiency"][k] is not None]
            c["efficiency"][k] = {
                "reached": len(hit),
                "of": len(c["seeds"]),
                "hops_mean": float(np.mean([h["hops"] for h in hit])) if hit else None,
                "wall_s_mean": float(np.mean([h["wall_s"] for h in hit])) if hit else None,
            }
    refs = [{"eval_seeds": list(k), "score_cm": v} for k, v in reference.items()]
    return {"configs": configs, "anchors": dict(anchors), "efficiency_reference": refs}


def held_out_scores(results: Sequence[Any], scenarios: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Per policy spec: the leaderboard's cells and ranking row (normalized by its
    anchors, which `results` must hold)."""
    table = lb.cells(results)
    ranks = {r["policy"]: r for r in lb.ranking(table, scenarios)}
    per: dict[str, dict[str, Any]] = {}
    for c in table:
        per.setdefault(c["policy"], {"per_scenario_cm": {}, "normalized": {}})
        per[c["policy"]]["per_scenario_cm"][c["scenario"]] = c["score_cm"]
        per[c["policy"]]["normalized"][c["scenario"]] = c["normalized"]
    for spec, r in ranks.items():
        per[spec].update(overall_score_cm=r["overall_score_cm"], normalized_mean=r["normalized_mean"], falls=r["falls"])
    return per


def markdown(doc: Mapping[str, Any], meta: Mapping[str, Any]) -> str:
    seeds = seeds_text(meta["eval_seeds"])
    a = doc["anchors"]
    refs = ", ".join(
        f"{fmt(r['score_cm'])} cm on seeds {seeds_text(r['eval_seeds'])}" for r in doc["efficiency_reference"]
    )
    lines = [
        "# Zoo: learned controllers over training seeds",
        "",
        f"Generated by `{meta['command']}` (docs/harness.md, Zoo). Each config is one",
        f"hyperparameter file trained from {len(meta['train_seeds'])} training seeds "
        f"({', '.join(map(str, meta['train_seeds']))});",
        f"each kept actor is scored by the harness on the leaderboard's scenarios and held-out seeds {seeds}.",
        "`overall`: the mean tracking score (cm) over the scenarios; `normalized`: the mean over the",
        f"scenarios of (score(`{lb.NORMALIZED_ZERO}`) - score) / (score(`{lb.NORMALIZED_ZERO}`) - "
        f"score(`{lb.NORMALIZED_ONE}`)).",
        "Both are given as the mean over training seeds with its 95 % Student-t interval over",
        "training seeds in brackets. Anchors on the same seeds: "
        f"`{lb.NORMALIZED_ZERO}` {fmt(a[lb.NORMALIZED_ZERO]['overall_score_cm'])} cm, "
        f"`{lb.NORMALIZED_ONE}` {fmt(a[lb.NORMALIZED_ONE]['overall_score_cm'])} cm overall.",
        f"hopper_env {meta['package_version']}, plant version {meta['plant_version']}, "
        f"commit {meta['git_commit'] or 'unknown'}; {meta['machine']}.",
        "",
        "| config | algorithm | action | hops | normalized | overall (cm) | falls | train wall (s) |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]

    def ci(x: Mapping[str, Any], digits: int) -> str:
        lo, hi = x["ci95"]
        if x["mean"] is None:
            return "–"
        inner = "" if lo is None else f" [{fmt(lo, digits)}, {fmt(hi, digits)}]"
        return fmt(x["mean"], digits) + inner

    order = sorted(doc["configs"].items(), key=lambda kv: kv[1]["overall_score_cm"]["mean"] or math.inf)
    for name, c in order:
        lines.append(
            f"| `{name}` | {c['algorithm']} | {c['action']} | {c['timesteps']:,} | "
            f"{ci(c['normalized_mean'], 3)} | {ci(c['overall_score_cm'], 4)} | {c['falls']} | "
            f"{c['wall_time_s']:.0f} |"
        )
    lines += [
        "",
        "## Sample efficiency",
        "",
        f"Hops (and training wall time, s, evaluations included) until the learning curve's "
        f"`{EFFICIENCY_SCENARIO}` score on the",
        f"evaluation seeds first falls to {' and '.join(f'{t:g}x' for t in THRESHOLDS)} "
        f"`{lb.NORMALIZED_ONE}`'s on the same seeds "
        f"({refs}); "
        "means over the training seeds that reach it.",
        "",
        "| config | " + " | ".join(f"{t:g}x: reached / hops / wall" for t in THRESHOLDS) + " |",
        "|---|" + "---:|" * len(THRESHOLDS),
    ]
    for name, c in order:
        row = [f"`{name}`"]
        for t in THRESHOLDS:
            e = c["efficiency"][f"{t:g}x"]
            if not e["reached"]:
                row.append(f"0/{e['of']} / – / –")
            else:
                row.append(f"{e['reached']}/{e['of']} / {e['hops_mean']:,.0f} / {e['wall_s_mean']:.0f}")
        lines.append("| " + " | ".join(row) + " |")
    lines += [
        "",
        "## By training seed",
        "",
        "| config | seed | normalized | overall (cm) | falls | kept at hop | wall (s) | hops/s |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, c in order:
        for s in c["seeds"]:
            h = s["held_out"]
            lines.append(
                f"| `{name}` | {s['seed']} | {fmt(h['normalized_mean'], 3)} | {fmt(h['overall_score_cm'], 4)} | "
                f"{h['falls']} | {s['kept_timesteps']:,} | {s['wall_time_s']:.0f} | {s['steps_per_s']:.0f} |"
            )
    lines += ["", "Learning curves: `zoo.png` (mean and min-max band over training seeds)."]
    return "\n".join(lines) + "\n"


def figure(doc: Mapping[str, Any]) -> bytes:
    """Learning curves: per config the mean over training seeds of the evaluation
    score, with the band from the lowest to the highest seed, x in hops."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.6, 4.6), dpi=100)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, (name, c) in enumerate(sorted(doc["configs"].items())):
        curves = [s["curve"] for s in c["seeds"]]
        n = min(len(cv) for cv in curves)
        x = [cv["timesteps"] for cv in curves[0][:n]]
        y = np.array([[cv[i]["mean_cm"] for i in range(n)] for cv in curves])
        col = colors[j % len(colors)]
        ax.plot(x, y.mean(axis=0), color=col, marker=".", label=f"{name} ({len(curves)} seeds)")
        ax.fill_between(x, y.min(axis=0), y.max(axis=0), color=col, alpha=0.18)
    ax.set_yscale("log")
    ax.set_xlabel("training hops")
    ax.set_ylabel("mean tracking score on evaluation seeds (cm)")
    ax.set_title("Zoo learning curves: mean and min-max over training seeds")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
