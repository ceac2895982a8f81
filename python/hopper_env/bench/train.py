"""``hopper-bench train``: PPO, SAC or TD3 (stable-baselines3) on the native vector env.

The agent acts through :class:`hopper_env.sb3.HopperVecEnv` over the training
scenarios, in environment v1 (its reward: hop errors capped, a failure charged the hops
it loses); by default it learns the environment's residual action on ``exact_td_1d``
(a = 0 is the baseline). Every ``--eval-every`` steps the current actor is exported and scored by
the harness (``run_episode``, tracking score) on held-out evaluation seeds, which
gives the learning curve; the best evaluated actor is kept. See docs/harness.md,
Learned controllers.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hopper_env.bench import checkpoint, extras, memory
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.extras import require_rl
from hopper_env.bench.leaderboard import SCENARIOS_V1
from hopper_env.bench.output import Owner, adopt, publish
from hopper_env.bench.policies import describe
from hopper_env.bench.provenance import git_commit, scenario_hash, versions
from hopper_env.bench.seeds import check_training_seeds
from hopper_env.scenarios import resolve_scenario
from hopper_env.strict_json import is_finite_number
from hopper_env.wrappers import TRAIN_GAMMA, TRAIN_REWARD_SCALE

if TYPE_CHECKING:
    from hopper_env.learned import EnvSpec

ALGOS = ("ppo", "sac", "td3")
#: Default training and evaluation scenarios: the leaderboard's without the seeded drop
#: height (protocol 1's), so that no held-out episode is a training one.
DEFAULT_SCENARIOS = SCENARIOS_V1
#: Evaluation seeds: from the scored range 0-99 but above the leaderboard's 0-9, so
#: that the held-out leaderboard seeds are never seen, in training or in selection.
DEFAULT_EVAL_SEEDS = (90, 91, 92, 93, 94)
DEFAULT_RESIDUAL_SCALE = 0.002
#: The environment version trained in (docs/environment.md, Versions).
ENV_VERSION = 1
RESIDUAL_BASE = "exact_td_1d"
#: About 8.5 min idle on 2 cores: 700k took 11.6 (results/learned/default_idle/), and the
#: curve was within 0.001 cm of its best at 490k (docs/harness.md, Learned controllers).
DEFAULT_TIMESTEPS = 500_000
DEFAULT_REWARD_SCALE = TRAIN_REWARD_SCALE
#: Hyperparameters by algorithm (SB3 keyword arguments); ``--gamma`` etc. override.
DEFAULTS: dict[str, dict[str, Any]] = {
    "sac": {
        "learning_rate": 1e-3,
        "buffer_size": 200_000,
        "learning_starts": 1_000,
        "batch_size": 256,
        "tau": 0.01,
        "gamma": TRAIN_GAMMA,
        "train_freq": 1,
        "gradient_steps": 1,
        "ent_coef": "auto",
        "policy_kwargs": {"net_arch": [64, 64]},
    },
    "td3": {
        "learning_rate": 1e-3,
        "buffer_size": 200_000,
        "learning_starts": 1_000,
        "batch_size": 256,
        "tau": 0.005,
        "gamma": TRAIN_GAMMA,
        "train_freq": 1,
        "gradient_steps": 1,
        "policy_delay": 2,
        "target_policy_noise": 0.2,
        "target_noise_clip": 0.5,
        # Gaussian exploration noise of this std on the action (SB3's NormalActionNoise);
        # TD3's policy is deterministic, so without it the agent does not explore.
        "action_noise_std": 0.1,
        "policy_kwargs": {"net_arch": [64, 64]},
    },
    "ppo": {
        "learning_rate": 3e-4,
        "n_steps": 256,
        "batch_size": 256,
        "n_epochs": 10,
        "gamma": TRAIN_GAMMA,
        "gae_lambda": 0.95,
        "clip_range": 0.2,
        "ent_coef": 0.0,
        "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -1.0},
    },
}


@dataclasses.dataclass
class TrainConfig:
    algo: str = "ppo"
    scenarios: Sequence[str] = DEFAULT_SCENARIOS
    timesteps: int = DEFAULT_TIMESTEPS
    seed: int = 100
    n_envs: int = 12
    out: Path = Path("results/learned/run")
    eval_every: int = DEFAULT_TIMESTEPS // 10
    eval_seeds: Sequence[int] = DEFAULT_EVAL_SEEDS
    eval_scenarios: Sequence[str] | None = None
    action: str = "residual"
    residual_scale: float = DEFAULT_RESIDUAL_SCALE
    fall_penalty: float | None = None
    reward_scale: float = DEFAULT_REWARD_SCALE
    keep: str = "best"
    torch_threads: int = 1
    overrides: dict[str, Any] = dataclasses.field(default_factory=dict)
    progress: bool = True
    #: The hyperparameter file the run was configured from (recorded in train.json).
    config: str | None = None
    #: The zoo's hash of what decides the run (bench/zoo.py), recorded for ``--resume``.
    run_key: str | None = None


#: What ``train`` writes into ``--out`` (its outputs and, while it runs, its checkpoint):
#: anything else there is the user's and makes ``train`` refuse the directory
#: (docs/harness.md, Learned controllers: outputs).
OUT_FILES = ("actor.npz", "model.zip", "train.json", "learning_curve.csv", "learning_curve.png", checkpoint.FILE)


class _TrainOwner(Owner):
    """``train --out``'s writer (bench/output.py, Ownership). A directory written before
    manifests holding only `OUT_FILES` is accepted when its ``train.json`` has
    ``hyperparameters`` or, for a run stopped before manifests existed, when it holds
    only a checkpoint whose ``state.json`` is of ``checkpoint.FORMAT``."""

    def _legacy(self, out: Path) -> None:
        names = {p.name for p in out.iterdir()}
        if names == {checkpoint.FILE} and checkpoint.is_checkpoint(out / checkpoint.FILE):
            return
        super()._legacy(out)


OWNER = _TrainOwner(checkpoint.FAMILY, OUT_FILES, {}, "train.json:hyperparameters")


def check(cfg: TrainConfig) -> None:
    from hopper_env.tuned import L_SET_MAX, L_SET_MIN

    if cfg.algo not in ALGOS:
        raise HarnessError(f"--algo must be one of {', '.join(ALGOS)}, got '{cfg.algo}'")
    check_training_seeds([cfg.seed], "--seed", "trained")
    if cfg.timesteps < 1:
        raise HarnessError(f"--timesteps must be at least 1, got {cfg.timesteps}")
    if cfg.n_envs < len(cfg.scenarios):
        n_sc = len(cfg.scenarios)
        raise HarnessError(f"--n-envs must be at least the number of scenarios ({n_sc}), got {cfg.n_envs}")
    if cfg.eval_every < 1:
        raise HarnessError(f"--eval-every must be at least 1, got {cfg.eval_every}")
    if not cfg.eval_seeds or len(set(cfg.eval_seeds)) != len(cfg.eval_seeds):
        raise HarnessError("--eval-seeds must list at least one seed, none twice")
    if cfg.action not in ("residual", "normalized"):
        raise HarnessError(f"--action must be residual or normalized, got '{cfg.action}'")
    # At most the width of the setting range (docs/environment.md, Action), to the um.
    width = round(L_SET_MAX - L_SET_MIN, 6)
    if not (math.isfinite(cfg.residual_scale) and 0 < cfg.residual_scale <= width):
        raise HarnessError(f"--residual-scale must be in (0, {width:g}] m, got {cfg.residual_scale}")
    if cfg.fall_penalty is not None and not (math.isfinite(cfg.fall_penalty) and 0 <= cfg.fall_penalty <= 1e6):
        raise HarnessError(f"--fall-penalty must be in [0, 1e6], got {cfg.fall_penalty}")
    if not (math.isfinite(cfg.reward_scale) and cfg.reward_scale > 0):
        raise HarnessError(f"--reward-scale must be a positive number, got {cfg.reward_scale}")
    if cfg.keep not in ("best", "last"):
        raise HarnessError(f"--keep must be best or last, got '{cfg.keep}'")
    if cfg.torch_threads < 1:
        raise HarnessError(f"--torch-threads must be at least 1, got {cfg.torch_threads}")
    for k, v in cfg.overrides.items():
        if k not in DEFAULTS[cfg.algo]:
            raise HarnessError(f"unknown {cfg.algo} hyperparameter '{k}'; known: {', '.join(DEFAULTS[cfg.algo])}")
        _check_hyper(k, v, DEFAULTS[cfg.algo][k], cfg.algo)
    # Sizes within their ranges may still not fit together: refused before SB3 allocates.
    memory.check_train(cfg.algo, {**DEFAULTS[cfg.algo], **cfg.overrides}, cfg.n_envs)


#: Hyperparameters that may be 0; every other integer one is a count of at least 1.
_MAY_BE_ZERO = ("learning_starts",)
#: Hyperparameters that are fractions in [0, 1].
_FRACTIONS = ("gamma", "gae_lambda", "tau", "action_noise_std")


#: At most this many hidden layers in ``policy_kwargs.net_arch``.
MAX_LAYERS = 64


def _check_hyper(key: str, value: Any, default: Any, algo: str) -> None:
    """A ``--hyper`` value of the kind and range of its default, so that SB3's own
    asserts (``n_steps=0``) never reach the user (docs/harness.md, Guarantees)."""
    if isinstance(default, dict):
        if not isinstance(value, dict):
            raise HarnessError(f"--hyper {key} must be a JSON object, got {json.dumps(value)}")
        if "net_arch" in value:
            _check_net_arch(value["net_arch"], algo)
        return
    if key == "ent_coef" and value == "auto":
        return
    if isinstance(default, int) and not isinstance(default, bool):
        lo = 0 if key in _MAY_BE_ZERO else 1
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= 2**31 - 1:
            raise HarnessError(f"--hyper {key} must be an integer in [{lo}, 2^31 - 1], got {json.dumps(value)}")
        return
    hi = 1.0 if key in _FRACTIONS else 1e6
    if not is_finite_number(value) or not 0 <= value <= hi or (key == "learning_rate" and value == 0):
        raise HarnessError(
            f"--hyper {key} must be a number in [0, {hi:g}] (learning_rate > 0), got {json.dumps(value)}"
        )


def _check_net_arch(arch: Any, algo: str) -> None:
    """``policy_kwargs.net_arch``: a list of hidden widths, or SB3's object of them
    (``pi`` and ``vf`` for PPO, ``pi`` and ``qf`` for SAC and TD3)."""
    keys = ("pi", "vf") if algo == "ppo" else ("pi", "qf")
    lists = list(arch.values()) if isinstance(arch, dict) else [arch]
    ok = not isinstance(arch, dict) or (bool(arch) and set(arch) <= set(keys))
    for widths in lists:
        ok = ok and isinstance(widths, list) and len(widths) <= MAX_LAYERS
        ok = ok and all(not isinstance(w, bool) and isinstance(w, int) and 1 <= w <= 2**31 - 1 for w in widths)
    if not ok:
        raise HarnessError(
            f"--hyper policy_kwargs.net_arch must be a list of at most {MAX_LAYERS} integers in [1, 2^31 - 1] "
            f"(or an object of such lists under {' and '.join(keys)}), got {json.dumps(arch)[:80]}"
        )


#: A hyperparameter file's keys (configs/rl/, docs/harness.md, Hyperparameter files) and
#: the TrainConfig field each sets; ``hyper`` and ``why`` are read apart.
CONFIG_FIELDS = {
    "algo": "algo",
    "action": "action",
    "timesteps": "timesteps",
    "n_envs": "n_envs",
    "residual_scale": "residual_scale",
    "reward_scale": "reward_scale",
    "scenarios": "scenarios",
}
CONFIG_FORMAT = "hopper_env.rl_config/1"


def load_config(path: str | Path) -> dict[str, Any]:
    """A hyperparameter file: a strict JSON object with `format`, `algo`, `action`,
    `timesteps` (the budget in hops), optional `n_envs`, `residual_scale`,
    `reward_scale`, `scenarios`, `hyper` (SB3 keyword arguments, checked as ``--hyper``)
    and `why`: a reason for the budget and for every value in `hyper`. Returns the
    TrainConfig fields it sets, with ``overrides`` for `hyper`; a HarnessError names
    any key that is unknown, missing or out of range."""
    from hopper_env import strict_json

    p = Path(path)
    try:
        doc = strict_json.load_file(p, "--config")
    except ValueError as e:
        raise HarnessError(str(e)) from None
    if not isinstance(doc, dict):
        raise HarnessError(f"--config {p} must hold a JSON object")
    known = {"format", "hyper", "why", *CONFIG_FIELDS}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise HarnessError(f"--config {p}: unknown key '{unknown[0]}'; known: {', '.join(sorted(known))}")
    if doc.get("format") != CONFIG_FORMAT:
        raise HarnessError(
            f"--config {p}: field 'format' must be '{CONFIG_FORMAT}', got {json.dumps(doc.get('format'))}"
        )
    for key in ("algo", "action", "timesteps"):
        if key not in doc:
            raise HarnessError(f"--config {p}: field '{key}' is missing")
    hyper = doc.get("hyper", {})
    why = doc.get("why", {})
    if not isinstance(hyper, dict) or not isinstance(why, dict):
        raise HarnessError(f"--config {p}: fields 'hyper' and 'why' must be JSON objects")
    for key in ("timesteps", *hyper):
        if not isinstance(why.get(key), str) or not why[key].strip():
            raise HarnessError(f"--config {p}: field 'why' must give a reason for '{key}'")
    for key in ("timesteps", "n_envs"):
        v = doc.get(key, 1)
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 10**9:
            raise HarnessError(f"--config {p}: field '{key}' must be an integer in [1, 1e9], got {json.dumps(v)}")
    scenarios = doc.get("scenarios", list(DEFAULT_SCENARIOS))
    if not isinstance(scenarios, list) or not scenarios or not all(isinstance(x, str) for x in scenarios):
        raise HarnessError(f"--config {p}: field 'scenarios' must be a non-empty list of scenario names")
    out = {field: doc[key] for key, field in CONFIG_FIELDS.items() if key in doc}
    out["overrides"] = dict(hyper)
    return out


def train_scenario(spec: str, fall_penalty: float | None) -> tuple[str, dict[str, Any]]:
    """The training copy of a scenario: as it is, or with its `fall_penalty` overridden
    (the reward only; the harness's scores do not depend on it)."""
    name, text = resolve_scenario(spec)
    sc = json.loads(text)
    if fall_penalty is not None:
        sc["fall_penalty"] = fall_penalty
    return name, sc


def env_spec(cfg: TrainConfig) -> EnvSpec:
    """The environment trained in, which the exported actor declares: v1, in the
    residual mode on `RESIDUAL_BASE` or the normalized one."""
    from hopper_env import learned

    if cfg.action == "residual":
        return learned.EnvSpec("residual", ENV_VERSION, RESIDUAL_BASE, cfg.residual_scale)
    return learned.EnvSpec("normalized", ENV_VERSION)


def evaluate(actor_path: Path, scenarios: Sequence[str], seeds: Sequence[int]) -> dict[str, Any]:
    """Mean tracking score (cm) per scenario over `seeds` of the actor file, and the
    falls, through the harness's episode loop."""
    from hopper_env.bench.referee import run_episode

    return evaluate_spec(f"learned:{actor_path}", scenarios, seeds, run_episode)


def evaluate_spec(spec: str, scenarios: Sequence[str], seeds: Sequence[int], run: Callable[..., Any]) -> dict[str, Any]:
    per: dict[str, float] = {}
    falls = 0
    for sc in scenarios:
        scores = []
        for s in seeds:
            r = run(sc, spec, s)
            scores.append(float(r.metrics["tracking_score_cm"]))
            falls += int(r.metrics["falls"])
        per[sc] = float(np.mean(scores))
    return {"mean_cm": float(np.mean(list(per.values()))), "per_scenario_cm": per, "falls": falls}


def train(cfg: TrainConfig, resume: bool = False) -> dict[str, Any]:
    """Trains, evaluates along the way, writes the outputs into ``cfg.out``; returns
    the ``train.json`` document. With `resume`, continues from the checkpoint that an
    interrupted run of the same settings left in ``cfg.out`` (docs/harness.md, Resuming
    a run); without it, such a checkpoint is refused rather than overwritten."""
    check(cfg)
    out = Path(cfg.out)
    # Before any work: a file of the user's in `out` is never overwritten (the command
    # holds the lock; a library caller gets the same refusal).
    OWNER(out)
    adopt(out, OWNER.family)
    saved = checkpoint.read(out, checkpoint.key(cfg)) if resume else None
    if not resume and (out / checkpoint.FILE).exists():
        raise HarnessError(
            f"{out} holds the checkpoint of an unfinished run ({checkpoint.FILE}): pass --resume to "
            "continue it, or delete the file to start over"
        )
    require_rl("train")
    from hopper_env.bench.referee import run_episode

    run = _setup(cfg, out)
    baseline = {
        name: evaluate_spec(name, run.eval_scenarios, cfg.eval_seeds, run_episode) for name in ("exact_td_1d", "oracle")
    }
    learnt = _learn(cfg, run, out, saved)
    doc = _document(cfg, run, learnt, baseline)
    files: dict[str, str | bytes] = dict(learnt.files)
    files["train.json"] = json.dumps(doc, indent=2, allow_nan=False) + "\n"
    files["learning_curve.csv"] = curve_csv(learnt.curve, run.eval_scenarios)
    try:
        files["learning_curve.png"] = curve_png(learnt.curve, run.eval_scenarios, baseline, cfg.algo.upper())
    except ImportError:
        pass
    # All at once, with their manifest; the checkpoint goes with the old contents, so
    # a run killed before here can still be resumed (bench/output.py, publish).
    publish(out, files, OWNER)
    return doc


@dataclasses.dataclass
class _Run:
    """What a training run sets up before it learns."""

    named: list[tuple[str, dict[str, Any]]]
    eval_scenarios: list[str]
    spec: EnvSpec
    venv: Any
    model: Any
    hyper: dict[str, Any]
    lost_hop_cost: float
    train_seeds: list[int]


def _setup(cfg: TrainConfig, out: Path) -> _Run:
    """The scenarios, the normalised vector env and the SB3 model, seeded with
    ``cfg.seed`` in this order (same seed, same bits)."""
    import torch
    from stable_baselines3 import PPO, SAC, TD3
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.utils import set_random_seed

    from hopper_env import sb3

    eval_scenarios = list(cfg.eval_scenarios or cfg.scenarios)
    named = [train_scenario(s, cfg.fall_penalty) for s in cfg.scenarios]
    for s in eval_scenarios:
        resolve_scenario(s)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(cfg.torch_threads)
    set_random_seed(cfg.seed)
    spec = env_spec(cfg)
    scenarios = [sc for _, sc in named]
    venv = sb3.training_vec_env(scenarios, cfg.n_envs, cfg.seed, cfg.reward_scale, **spec.env_kwargs())
    lost_hop_cost = venv.unwrapped.venvs[0].lost_hop_cost
    hyper = {**DEFAULTS[cfg.algo], **cfg.overrides}
    cls = {"sac": SAC, "td3": TD3, "ppo": PPO}[cfg.algo]
    kwargs = dict(hyper)
    if "action_noise_std" in kwargs:
        std = kwargs.pop("action_noise_std")
        dim = venv.action_space.shape[0]
        kwargs["action_noise"] = NormalActionNoise(np.zeros(dim), np.full(dim, std)) if std > 0 else None
    try:
        model = cls("MlpPolicy", venv, seed=cfg.seed, device="cpu", verbose=0, **kwargs)
    except (AssertionError, ValueError, TypeError) as e:
        # SB3 checks combinations (batch_size against n_steps x n_envs) with asserts.
        raise HarnessError(f"{cfg.algo} refused the hyperparameters: {describe(e)}") from None
    except (MemoryError, RuntimeError) as e:
        # Past the estimate of bench/memory.py (a machine short of free memory): torch's
        # allocation error or numpy's MemoryError, as one line.
        raise HarnessError(
            f"{cfg.algo} could not allocate its model with these sizes (buffer_size, n_steps, "
            f"batch_size, policy_kwargs.net_arch, --n-envs): {describe(e)[:200]}"
        ) from None
    train_seeds = list(range(cfg.seed, cfg.seed + cfg.n_envs))
    return _Run(named, eval_scenarios, spec, venv, model, hyper, lost_hop_cost, train_seeds)


@dataclasses.dataclass
class _Learnt:
    curve: list[dict[str, Any]]
    best: dict[str, Any]
    final_seeds: list[int]
    wall: float
    eval_time: float
    load_start: tuple[float, float, float]
    load_end: tuple[float, float, float]
    resumed_at: list[int]
    #: ``actor.npz`` and ``model.zip``, the kept actor and model.
    files: dict[str, bytes]


def _start(run: _Run, saved: checkpoint.Saved | None, tmp: Path, out: Path) -> tuple[Any, ...]:
    """The training loop's state at its start: fresh, or `saved`'s (read from `out`;
    its model and env then replace `run`'s, and its kept files go to `tmp`)."""
    if saved is None:
        return [], {"mean_cm": math.inf}, [0.0], os.getloadavg(), [], 0.0
    run.model, run.venv = checkpoint.restore(saved, run, tmp, out / checkpoint.FILE)
    st = saved.state
    best = st["best"]
    if "path" in best:
        best["path"] = tmp / best["path"]
    resumed_at = [*st["resumed_at"], int(run.model.num_timesteps)]
    return st["curve"], best, [st["eval_time_s"]], tuple(st["loadavg_start"]), resumed_at, st["wall_s"]


def _learn(cfg: TrainConfig, run: _Run, out: Path, saved: checkpoint.Saved | None = None) -> _Learnt:
    """Learns for ``cfg.timesteps``, evaluating every ``cfg.eval_every`` steps, and
    keeps the best (or last) evaluated actor as ``actor.npz`` and ``model.zip`` (their
    bytes in ``files``; ``train`` publishes them). After
    each evaluation, at the start of the next rollout (where SB3's state is whole: the
    last update done, every transition stored), writes ``checkpoint.FILE`` into `out`;
    `saved` is such a checkpoint to continue from."""
    from stable_baselines3.common.callbacks import BaseCallback

    from hopper_env import learned, sb3

    selection_seeds = list(cfg.eval_seeds) if cfg.keep == "best" else []
    # The kept actor and model live outside `out` until the run ends (the checkpoint
    # carries them), so that a killed run leaves no folder there.
    tmp = Path(tempfile.mkdtemp(prefix="hopper-train-"))
    curve, best, eval_time, load_start, resumed_at, elapsed = _start(run, saved, tmp, out)
    model, venv = run.model, run.venv
    t0 = time.monotonic() - elapsed

    def header_extra(steps: int) -> dict[str, Any]:
        return {"train_seeds": run.train_seeds, "timesteps": steps, "scenarios": [n for n, _ in run.named]}

    def do_eval(steps: int) -> None:
        te = time.monotonic()
        path = tmp / f"actor_{steps}.npz"
        sb3.export_actor(model, path, run.spec, venv, extra=header_extra(steps))
        res = evaluate(path, run.eval_scenarios, cfg.eval_seeds)
        row = {"timesteps": steps, "wall_s": round(time.monotonic() - t0, 3), **res}
        curve.append(row)
        if cfg.keep == "last" or res["mean_cm"] < best["mean_cm"] or not math.isfinite(best["mean_cm"]):
            best.clear()
            best.update(res, timesteps=steps, path=path, obs_norm=sb3.obs_norm_doc(venv))
            model.save(tmp / "best_model.zip")
        eval_time[0] += time.monotonic() - te
        bar.set_postfix(eval_cm=f"{res['mean_cm']:.3f}", best_cm=f"{best['mean_cm']:.3f}")

    def save_checkpoint(next_eval: int) -> None:
        state = {
            "curve": curve,
            "best": {**best, "path": best["path"].name} if "path" in best else best,
            "next_eval": next_eval,
            "eval_time_s": eval_time[0],
            "wall_s": time.monotonic() - t0,
            "loadavg_start": list(load_start),
            "resumed_at": resumed_at,
        }
        checkpoint.write(out, checkpoint.key(cfg), state, model, venv, tmp)

    bar = extras.progress(cfg.timesteps, cfg.progress, "hop", "train")  # tqdm: hops/s, time left
    bar.update(min(int(model.num_timesteps), cfg.timesteps))

    class Progress(BaseCallback):  # type: ignore[misc,unused-ignore]
        def __init__(self) -> None:
            super().__init__()
            self._next = saved.state["next_eval"] if saved is not None else cfg.eval_every
            self._unsaved = False

        def _on_rollout_start(self) -> None:
            if self._unsaved:
                save_checkpoint(self._next)
                self._unsaved = False

        def _on_step(self) -> bool:
            # The last rollout may run past the total; the bar stops at it.
            bar.update(max(0, min(self.num_timesteps, cfg.timesteps) - bar.n))
            if self.num_timesteps >= self._next:
                self._next += cfg.eval_every
                do_eval(self.num_timesteps)
                self._unsaved = True
            return True

    final_seeds = sorted(set(run.train_seeds) | set(selection_seeds))
    try:
        # SB3 counts on from the loaded num_timesteps; the schedules see the same total.
        remaining = cfg.timesteps - int(model.num_timesteps)
        model.learn(total_timesteps=remaining, callback=Progress(), reset_num_timesteps=saved is None)
        if not curve or curve[-1]["timesteps"] != model.num_timesteps:
            do_eval(model.num_timesteps)
        wall = time.monotonic() - t0
        load_end = os.getloadavg()
        # The kept actor, its header naming every seed that shaped it (selection included).
        kept = learned.load(best["path"])
        extra = {**header_extra(best["timesteps"]), "train_seeds": final_seeds}
        learned.save(tmp / "actor.npz", {**kept.header, **extra}, _weights(best["path"]))
        files = {"actor.npz": (tmp / "actor.npz").read_bytes(), "model.zip": (tmp / "best_model.zip").read_bytes()}
    finally:
        bar.close()
        venv.close()
        shutil.rmtree(tmp, ignore_errors=True)
    return _Learnt(curve, best, final_seeds, wall, eval_time[0], load_start, load_end, resumed_at, files)


def _document(cfg: TrainConfig, run: _Run, learnt: _Learnt, baseline: dict[str, Any]) -> dict[str, Any]:
    """``train.json``: what was trained, how, the kept actor's scores and provenance."""
    best, curve, wall = learnt.best, learnt.curve, learnt.wall
    return {
        "format": "hopper_env.train/1",
        "algorithm": cfg.algo.upper(),
        "config": cfg.config,
        "run_key": cfg.run_key,
        "hyperparameters": run.hyper,
        "timesteps": int(run.model.num_timesteps),
        "kept": {"rule": cfg.keep, "timesteps": best["timesteps"], "eval_mean_cm": best["mean_cm"]},
        "seed": cfg.seed,
        "n_envs": cfg.n_envs,
        "train_seeds": learnt.final_seeds,
        "env_seeds": run.train_seeds,
        "eval_seeds": list(cfg.eval_seeds),
        "eval_every": cfg.eval_every,
        "scenarios": [n for n, _ in run.named],
        "scenario_hashes": {n: scenario_hash(json.dumps(sc)) for n, sc in run.named},
        "eval_scenarios": run.eval_scenarios,
        "env": run.spec.to_json(),
        "obs_norm": best["obs_norm"],
        "lost_hop_cost": run.lost_hop_cost,
        "fall_penalty": cfg.fall_penalty,
        "reward_scale": cfg.reward_scale,
        "eval_final": {k: v for k, v in curve[-1].items() if k != "wall_s"},
        "eval_kept": {k: best[k] for k in ("mean_cm", "per_scenario_cm", "falls")},
        "eval_baselines": baseline,
        "wall_time_s": round(wall, 3),
        # Hops at which the run was resumed from a checkpoint (docs/harness.md, Resuming a run).
        "resumed_at": learnt.resumed_at,
        "eval_time_s": round(learnt.eval_time, 3),
        "steps_per_s": round(run.model.num_timesteps / max(wall - learnt.eval_time, 1e-9), 1),
        "machine": {
            "cpus": os.cpu_count(),
            "torch_threads": cfg.torch_threads,
            "loadavg_start": [round(x, 2) for x in learnt.load_start],
            "loadavg_end": [round(x, 2) for x in learnt.load_end],
        },
        "versions": versions("stable-baselines3", "torch", "numpy", "gymnasium"),
        "git_commit": git_commit(),
    }


def _weights(path: Path) -> list[tuple[Any, Any]]:
    with np.load(path, allow_pickle=False) as z:
        n = sum(1 for k in z.files if k.startswith("w"))
        return [(z[f"w{i}"], z[f"b{i}"]) for i in range(n)]


def curve_csv(curve: Sequence[dict[str, Any]], scenarios: Sequence[str]) -> str:
    cols = ["timesteps", "wall_s", "mean_cm", "falls", *(f"{s}_cm" for s in scenarios)]
    lines = [",".join(cols)]
    for c in curve:
        cells = [repr(c["timesteps"]), repr(c["wall_s"]), repr(c["mean_cm"]), repr(c["falls"])]
        cells += [repr(c["per_scenario_cm"][s]) for s in scenarios]
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def curve_png(curve: Sequence[dict[str, Any]], scenarios: Sequence[str], baselines: dict[str, Any], algo: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = [c["timesteps"] for c in curve]
    fig, ax = plt.subplots(figsize=(7.2, 4.4), dpi=100)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, s in enumerate(scenarios):
        col = colors[j % len(colors)]
        ax.plot(x, [c["per_scenario_cm"][s] for c in curve], color=col, marker=".", label=s)
        ax.axhline(baselines["exact_td_1d"]["per_scenario_cm"][s], color=col, ls="--", lw=0.8)
    ax.plot(x, [c["mean_cm"] for c in curve], color="k", lw=2, label="mean")
    ax.axhline(baselines["exact_td_1d"]["mean_cm"], color="k", ls="--", lw=1, label="exact_td_1d (dashed)")
    ax.set_yscale("log")
    ax.set_xlabel("training steps (hops)")
    ax.set_ylabel("tracking score on eval seeds (cm)")
    ax.set_title(f"{algo}: held-out evaluation during training")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
