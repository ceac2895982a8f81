"""The short search of hyperparameters from scratch (issue 24, item 1; docs/harness.md,
Hyperparameter files): variants of ``configs/rl/sac_normalized.json``,
``td3_normalized.json`` and ``ppo_normalized.json``, each trained from one training
seed that the zoo does not use, ranked by the run's own learning curve (the evaluation seeds 90-94 of the
training scenarios, which every kept actor names among its training seeds). No
leaderboard seed (0-9) is flown, so the zoo's held-out scores stay held out.

    python -m research.rl_search --out results/learned/search

writes ``<out>/search.md``, ``search.json`` and ``<variant>/train.json`` with
``learning_curve.csv`` (the actors are not kept: a variant that wins becomes a config
file and the zoo trains it from its own seeds). ``--only NAME`` runs some variants,
``--workers N`` runs N at a time (each with one torch thread), ``--report-only`` only
tabulates the variants already in ``--out``; progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from hopper_env.bench import train as tr
from hopper_env.bench.provenance import git_commit, versions
from hopper_env.bench.reports import fmt

ROOT = Path(__file__).resolve().parent.parent
#: A training seed outside the zoo's (100, 200, 300): the search cannot pick a variant
#: for the luck of a seed the zoo then reports.
SEARCH_SEED = 400
#: The hypothesis behind the gs4 variants: with 12 environments and SB3's
#: train_freq = 1 (one call of the vector env), gradient_steps = 1 is one update per 12
#: transitions, a twelfth of the replay ratio SAC and TD3 are usually run at.
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "sac_shipped": ("sac_normalized", {}),
    "sac_gs4": ("sac_normalized", {"gradient_steps": 4}),
    # gs4 learnt the vertical runs and fell on every lateral one: SAC's automatic entropy
    # keeps the training actions wide, so the lateral episodes end early in training.
    "sac_gs4_ent0.01": ("sac_normalized", {"gradient_steps": 4, "ent_coef": 0.01}),
    # ent0.01 lasted every lateral run; the shipped replay ratio, three times the hops.
    "sac_ent0.01_240k": ("sac_normalized", {"ent_coef": 0.01, "timesteps": 240_000}),
    "td3_shipped": ("td3_normalized", {}),
    "td3_gs4": ("td3_normalized", {"gradient_steps": 4}),
    # The shipped file on seed 400 was still improving at its 80k hops.
    "td3_240k": ("td3_normalized", {"timesteps": 240_000}),
    # The settings that score well span a few mm of the [-1, 1] = 93 mm range: TD3's
    # action noise (0.1, about 5 mm) and target smoothing (0.2 clipped at 0.5) blur the
    # critic over a wider band than the one the actor has to find.
    "td3_lownoise": (
        "td3_normalized",
        {"action_noise_std": 0.03, "target_policy_noise": 0.05, "target_noise_clip": 0.1},
    ),
    # The same reasoning for SAC: a fixed entropy weight ten times below ent0.01's.
    "sac_ent0.001": ("sac_normalized", {"ent_coef": 0.001}),
    # td3_240k was still improving; on the idle machine 80k hops take about a minute, so
    # nine times the zoo's budget fits the 15 minutes a seed.
    "td3_720k": ("td3_normalized", {"timesteps": 720_000}),
    # SAC's shipped values at three times the hops (only ent0.01 was run that long).
    "sac_240k": ("sac_normalized", {"timesteps": 240_000}),
    # sac_240k was still improving (3.34 cm): nine times the zoo's budget, as td3_720k.
    "sac_720k": ("sac_normalized", {"timesteps": 720_000}),
    # PPO from scratch: log_std_init -1 is an initial std of 0.37, about 33 mm below the
    # centre in the v1 map (90 mm per unit there), ten times the band that scores well;
    # -2.5 (0.08, about 7 mm). Twice the budget, so that its curve also shows the zoo's
    # 300k (the learning rate is constant: the first half is the 300k run).
    "ppo_logstd-2.5_600k": (
        "ppo_normalized",
        {"policy_kwargs": {"net_arch": [64, 64], "log_std_init": -2.5}, "timesteps": 600_000},
    ),
}
#: Variant keys that are TrainConfig fields, not SB3 hyperparameters.
_FIELDS = ("timesteps",)


def _config(name: str) -> tr.TrainConfig:
    base, extra = VARIANTS[name]
    path = ROOT / "configs" / "rl" / f"{base}.json"
    fields = tr.load_config(path)
    overrides = {**fields.pop("overrides"), **{k: v for k, v in extra.items() if k not in _FIELDS}}
    fields.update({k: v for k, v in extra.items() if k in _FIELDS})
    return tr.TrainConfig(
        **fields,
        overrides=overrides,
        seed=SEARCH_SEED,
        eval_every=8_000,  # the zoo's: a tenth of 80k
        config=str(path.relative_to(ROOT)),
        progress=False,
    )


def run_variant(name: str) -> dict[str, Any]:
    """Trains one variant in a temporary directory; returns its train.json and curve."""
    cfg = _config(name)
    tmp = Path(tempfile.mkdtemp(prefix=f"hopper-search-{name}-"))
    try:
        cfg.out = tmp
        doc = tr.train(cfg)
        curve = (tmp / "learning_curve.csv").read_text()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"name": name, "train": doc, "curve_csv": curve}


def _row(name: str, doc: dict[str, Any]) -> dict[str, Any]:
    base, extra = VARIANTS[name]
    return {
        "variant": name,
        "config": base,
        "changed": extra,
        "timesteps": doc["timesteps"],
        "kept_at": doc["kept"]["timesteps"],
        "eval_kept_cm": doc["eval_kept"]["mean_cm"],
        "eval_kept_falls": doc["eval_kept"]["falls"],
        "eval_final_cm": doc["eval_final"]["mean_cm"],
        "eval_final_falls": doc["eval_final"]["falls"],
        "oracle_cm": doc["eval_baselines"]["oracle"]["mean_cm"],
        "wall_s": doc["wall_time_s"],
    }


def markdown(rows: list[dict[str, Any]], command: str) -> str:
    lines = [
        "# SAC, TD3 and PPO from scratch: the short search",
        "",
        f"Written by `{command}` (research/rl_search.py) at commit {git_commit()}. Each variant was "
        "trained by `python -m research.rl_search --out results/learned/search --only VARIANT ...` "
        "(at most two at a time, beside other jobs); its `<variant>/train.json` records the run.",
        "",
        f"Each variant is its config file with the changed values, trained once from training seed "
        f"{SEARCH_SEED} (not one of the zoo's). Scores are the run's own evaluation (tracking score in cm, "
        "mean over the six training scenarios and evaluation seeds 90-94): the kept (best) actor's and the "
        "last one's. The greedy oracle on the same episodes is the reference. Wall time on the shared "
        "2-core machine.",
        "",
        "| variant | config | changed | hops | kept at | kept (cm) | falls | last (cm) | falls | oracle (cm) "
        "| wall (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        changed = ", ".join(f"{k}={v}" for k, v in r["changed"].items()) or "(shipped)"
        lines.append(
            f"| `{r['variant']}` | `{r['config']}` | {changed} | {r['timesteps']} | {r['kept_at']} | "
            f"{fmt(r['eval_kept_cm'], 3)} | {r['eval_kept_falls']} | {fmt(r['eval_final_cm'], 3)} | "
            f"{r['eval_final_falls']} | {fmt(r['oracle_cm'], 3)} | {fmt(r['wall_s'], 0)} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m research.rl_search", description=__doc__)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--only", nargs="+", choices=sorted(VARIANTS), default=None)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--report-only", action="store_true", help="train nothing; tabulate the variants in --out")
    args = ap.parse_args(argv)
    names = [] if args.report_only else args.only or list(VARIANTS)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(max(1, args.workers)) as pool:
        for res in pool.imap_unordered(run_variant, names):
            d = out / res["name"]
            d.mkdir(exist_ok=True)
            (d / "train.json").write_text(json.dumps(res["train"], indent=2) + "\n")
            (d / "learning_curve.csv").write_text(res["curve_csv"])
            r = _row(res["name"], res["train"])
            print(f"{res['name']}: kept {r['eval_kept_cm']:.3f} cm ({time.monotonic() - t0:.0f} s)", file=sys.stderr)
    rows = []
    for name in VARIANTS:
        f = out / name / "train.json"
        if f.is_file():
            rows.append(_row(name, json.loads(f.read_text())))
    command = "python -m research.rl_search " + " ".join(argv if argv is not None else sys.argv[1:])
    doc = {"command": command, "seed": SEARCH_SEED, "rows": rows, "versions": versions("stable-baselines3", "torch")}
    (out / "search.json").write_text(json.dumps(doc, indent=2) + "\n")
    (out / "search.md").write_text(markdown(rows, command))
    return 0


if __name__ == "__main__":
    sys.exit(main())
