"""A training run's checkpoint, for ``hopper-bench train --resume`` (docs/harness.md,
Resuming a run).

One file, ``train.checkpoint.zip`` in the run's output folder, written atomically
after each evaluation and deleted when the run ends. It holds what the rest of the run
depends on, so that a resumed run ends with the same bits as one never stopped: the SB3
model (weights, optimizers, step counters, last observation, schedules), the
off-policy algorithms' replay buffer, the vector environment (every sub-environment's
state and random generator, through their pickling), ``VecNormalize``'s running
statistics, the global random generators (torch, numpy, random) and the action space's,
the learning curve so far and the kept actor. SB3's own files are pickles, so a
checkpoint is one too: it is trusted input, resume only checkpoints you wrote. What can
be checked without unpickling is checked (docs/harness.md, Resuming a run): the zip is
read member by member, each name one of ``MEMBERS`` or a kept file's (no absolute path,
no ``..``), ``state.json``'s fields by kind, and a member that does not load is one
line naming it.
"""

from __future__ import annotations

import dataclasses
import io
import json
import pickle
import random
import re
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from hopper_env.bench.errors import HarnessError
from hopper_env.bench.output import write_listed
from hopper_env.bench.provenance import versions

FILE = "train.checkpoint.zip"
FORMAT = "hopper_env.train_checkpoint/1"
#: The output family of ``train`` (bench/output.py, Ownership): the checkpoint is listed
#: in ``--out``'s manifest before it is written.
FAMILY = "train"
#: The members of a checkpoint besides the kept files; ``state.json``, ``model.zip``,
#: ``env.pkl`` and ``rng.pkl`` are required.
MEMBERS = ("state.json", "model.zip", "replay_buffer.pkl", "env.pkl", "rng.pkl")
REQUIRED = ("state.json", "model.zip", "env.pkl", "rng.pkl")
#: The kept actor (``actor_<hops>.npz``) and model: the only other members, under ``kept/``.
KEPT = re.compile(r"actor_\d+\.npz|best_model\.zip")
#: TrainConfig fields that do not decide what the run computes.
_NOT_KEY = ("out", "progress", "config")
_VERSIONS = ("stable-baselines3", "torch", "numpy", "gymnasium")


@dataclasses.dataclass
class Saved:
    """A checkpoint read back: the training loop's state and the file's other members."""

    state: dict[str, Any]
    members: dict[str, bytes]


def key(cfg: Any) -> dict[str, Any]:
    """The settings a checkpoint of the train.TrainConfig `cfg` is valid for, as JSON
    values (typed Any: bench/train.py imports this module)."""
    fields = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg) if f.name not in _NOT_KEY}
    out: dict[str, Any] = json.loads(json.dumps(fields, default=list))  # tuples -> lists, as read back
    return out


def write(out: Path, settings: dict[str, Any], state: dict[str, Any], model: Any, venv: Any, kept_dir: Path) -> None:
    """Writes the checkpoint of `model` training in `venv` into `out`; `kept_dir` holds
    the kept actor and model (``state["best"]["path"]`` and ``best_model.zip``)."""
    import torch

    members: dict[str, bytes] = {}
    buf = io.BytesIO()
    model.save(buf)
    members["model.zip"] = buf.getvalue()
    if getattr(model, "replay_buffer", None) is not None:
        buf = io.BytesIO()
        model.save_replay_buffer(buf)
        members["replay_buffer.pkl"] = buf.getvalue()
    monitor = venv.venv
    members["env.pkl"] = pickle.dumps(
        {
            "raw": monitor.venv,
            "monitor": {k: getattr(monitor, k) for k in ("episode_returns", "episode_lengths", "episode_count")},
            "normalize": venv,  # VecNormalize pickles its statistics without the env it wraps
        }
    )
    members["rng.pkl"] = pickle.dumps(
        {
            "torch": torch.get_rng_state(),
            "numpy": np.random.get_state(),
            "random": random.getstate(),
            "action_space": model.action_space.np_random.bit_generator.state,
        }
    )
    # Only the kept actor and model: `kept_dir` also holds every evaluated actor.
    best = state["best"].get("path")
    for name in ([best] if best else []) + ["best_model.zip"]:
        if (kept_dir / name).exists():
            members[f"kept/{name}"] = (kept_dir / name).read_bytes()
    doc = {"format": FORMAT, "settings": settings, "state": state, "versions": versions(*_VERSIONS)}
    members["state.json"] = json.dumps(doc, allow_nan=True).encode()
    zbuf = io.BytesIO()
    with zipfile.ZipFile(zbuf, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        for name, data in members.items():
            z.writestr(name, data)
    write_listed(out, FAMILY, FILE, zbuf.getvalue())


def read(out: Path, settings: dict[str, Any]) -> Saved | None:
    """The checkpoint in `out`, or None if there is none; a HarnessError if it is not a
    checkpoint (a member missing, unknown or misnamed; ``state.json`` without a field)
    or was written for other settings (naming the first that differs)."""
    path = out / FILE
    if not path.exists():
        return None
    members = _members(path)
    try:
        doc = json.loads(members["state.json"])
    except (ValueError, RecursionError) as e:
        raise _bad(path, f"state.json is not JSON ({type(e).__name__})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise HarnessError(f"--resume: {path} is not a {FORMAT} checkpoint; delete it to start over")
    was = doc.get("settings")
    if not isinstance(was, dict):
        raise _bad(path, "state.json has no field 'settings' (a JSON object)")
    _check_state(path, doc.get("state"), members)
    for name in sorted(set(was) | set(settings)):
        if was.get(name) != settings.get(name):
            raise HarnessError(
                f"--resume: the checkpoint in {out} is of a run with {name}={json.dumps(was.get(name))}, "
                f"not {json.dumps(settings.get(name))}; resume it with its settings or delete {FILE}"
            )
    return Saved(doc["state"], members)


def is_checkpoint(path: Path) -> bool:
    """Whether `path` is a zip whose ``state.json`` is of `FORMAT` (nothing unpickled):
    how a run stopped before manifests existed is told from a user's file."""
    try:
        with zipfile.ZipFile(path) as z:
            doc = json.loads(z.read("state.json"))
    except (OSError, zipfile.BadZipFile, KeyError, ValueError, RecursionError, EOFError, RuntimeError):
        return False
    return isinstance(doc, dict) and doc.get("format") == FORMAT


def _bad(path: Path, why: str) -> HarnessError:
    return HarnessError(f"--resume: {path} is not a readable checkpoint: {why}; delete it to start over")


def _members(path: Path) -> dict[str, bytes]:
    """The members of the checkpoint zip `path`, read one by one, each name checked
    before it is read: one of `MEMBERS` or ``kept/`` and a `KEPT` name, none twice,
    every required one present."""
    members: dict[str, bytes] = {}
    try:
        with zipfile.ZipFile(path) as z:
            for info in z.infolist():
                name = info.filename
                ok = name in MEMBERS or (name.startswith("kept/") and KEPT.fullmatch(name[5:]) is not None)
                if not ok or name in members:
                    what = "twice" if ok else "(only " + ", ".join(MEMBERS) + " and kept/ files)"
                    raise _bad(path, f"member '{name}' is not expected {what}")
                members[name] = z.read(info)
    except (OSError, zipfile.BadZipFile, EOFError, ValueError, NotImplementedError, RuntimeError) as e:
        raise _bad(path, type(e).__name__) from None
    missing = [n for n in REQUIRED if n not in members]
    if missing:
        raise _bad(path, f"member '{missing[0]}' is missing")
    return members


def _kind(v: Any, kind: str) -> bool:
    number = not isinstance(v, bool) and isinstance(v, (int, float))
    return {
        "number": number,
        "int": number and isinstance(v, int),
        "list": isinstance(v, list),
        "dict": isinstance(v, dict),
    }[kind]


#: ``state.json``'s ``state``: each field and its kind (see train._learn, save_checkpoint).
_STATE = {
    "curve": "list",
    "best": "dict",
    "next_eval": "int",
    "eval_time_s": "number",
    "wall_s": "number",
    "loadavg_start": "list",
    "resumed_at": "list",
}


#: A learning-curve row of ``state.curve`` and its fields' kinds.
_ROW = {"timesteps": "int", "wall_s": "number", "mean_cm": "number", "falls": "int", "per_scenario_cm": "dict"}


def _check_state(path: Path, state: Any, members: dict[str, bytes]) -> None:
    if not isinstance(state, dict):
        raise _bad(path, "state.json has no field 'state' (a JSON object)")
    for name, kind in _STATE.items():
        if not _kind(state.get(name), kind):
            raise _bad(path, f"state.json field 'state.{name}' is missing or not a JSON {kind}")
    best = state["best"]
    kinds = {"mean_cm": "number"}
    if "path" in best:
        kinds.update(timesteps="int", per_scenario_cm="dict", falls="int")
    for name, kind in kinds.items():
        if not _kind(best.get(name), kind):
            raise _bad(path, f"state.json field 'state.best.{name}' is missing or not a JSON {kind}")
    if "path" in best and (not isinstance(best["path"], str) or f"kept/{best['path']}" not in members):
        raise _bad(path, f"state.json field 'state.best.path' names no kept member, got {json.dumps(best['path'])}")
    for row in state["curve"]:
        if not isinstance(row, dict) or not all(_kind(row.get(k), t) for k, t in _ROW.items()):
            raise _bad(path, "state.json field 'state.curve' must hold evaluations (" + ", ".join(_ROW) + ")")
    if len(state["loadavg_start"]) != 3 or not all(_kind(x, "number") for x in state["loadavg_start"]):
        raise _bad(path, "state.json field 'state.loadavg_start' must be 3 numbers")
    if not all(_kind(x, "int") for x in state["resumed_at"]):
        raise _bad(path, "state.json field 'state.resumed_at' must be integers")


def _load(path: Path, member: str, load: Callable[[], Any]) -> Any:
    """`load()`, the unpickling of `member`; any failure one line naming it."""
    try:
        return load()
    except HarnessError:
        raise
    except Exception as e:  # a pickle runs arbitrary code: every failure is the member's
        raise _bad(path, f"member '{member}' does not load ({type(e).__name__}: {e})") from None


def restore(saved: Saved, run: Any, kept_dir: Path, path: Path = Path(FILE)) -> tuple[Any, Any]:
    """The model and vector env of `saved` (read from `path`), in place of the fresh
    ones of `run` (a train._Run; they are closed), with every random generator as it
    was; the kept files go to `kept_dir`. A member that does not load is a HarnessError
    naming it."""
    import torch
    from stable_baselines3.common.vec_env import VecMonitor

    m = saved.members
    run.venv.close()

    def env() -> Any:
        envs = pickle.loads(m["env.pkl"])
        monitor = VecMonitor(envs["raw"])
        for k, v in envs["monitor"].items():
            setattr(monitor, k, v)
        venv = envs["normalize"]
        venv.set_venv(monitor)
        return venv

    venv = _load(path, "env.pkl", env)
    # force_reset=False keeps the saved last observation: SB3 would otherwise reset the
    # environments, and the run would part from the uninterrupted one.
    model = _load(
        path,
        "model.zip",
        lambda: type(run.model).load(io.BytesIO(m["model.zip"]), env=venv, device="cpu", force_reset=False),
    )
    if "replay_buffer.pkl" in m:
        _load(path, "replay_buffer.pkl", lambda: model.load_replay_buffer(io.BytesIO(m["replay_buffer.pkl"])))
    for name, data in m.items():
        if name.startswith("kept/"):
            # The name was checked by _members: a plain file name, no separator.
            (kept_dir / name.removeprefix("kept/")).write_bytes(data)
    # Last: loading seeds the generators again (SB3's _setup_model).
    rng = _load(path, "rng.pkl", lambda: pickle.loads(m["rng.pkl"]))

    def seed() -> None:
        torch.set_rng_state(rng["torch"])
        np.random.set_state(rng["numpy"])
        random.setstate(rng["random"])
        model.action_space.np_random.bit_generator.state = rng["action_space"]

    _load(path, "rng.pkl", seed)
    return model, venv
