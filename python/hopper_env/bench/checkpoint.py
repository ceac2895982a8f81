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
checkpoint is one too: resume only checkpoints you wrote.
"""

from __future__ import annotations

import dataclasses
import io
import json
import pickle
import random
import zipfile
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
    checkpoint or was written for other settings (naming the first that differs)."""
    path = out / FILE
    if not path.exists():
        return None
    try:
        with zipfile.ZipFile(path) as z:
            members = {n: z.read(n) for n in z.namelist()}
        doc = json.loads(members["state.json"])
    except (OSError, zipfile.BadZipFile, KeyError, ValueError) as e:
        what = type(e).__name__
        raise HarnessError(f"--resume: {path} is not a readable checkpoint ({what}); delete it to start over") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise HarnessError(f"--resume: {path} is not a {FORMAT} checkpoint; delete it to start over")
    was = doc["settings"]
    for name in sorted(set(was) | set(settings)):
        if was.get(name) != settings.get(name):
            raise HarnessError(
                f"--resume: the checkpoint in {out} is of a run with {name}={json.dumps(was.get(name))}, "
                f"not {json.dumps(settings.get(name))}; resume it with its settings or delete {FILE}"
            )
    return Saved(doc["state"], members)


def restore(saved: Saved, run: Any, kept_dir: Path) -> tuple[Any, Any]:
    """The model and vector env of `saved`, in place of the fresh ones of `run` (a
    train._Run; they are closed), with every random generator as it was; the kept files go to `kept_dir`."""
    import torch
    from stable_baselines3.common.vec_env import VecMonitor

    m = saved.members
    run.venv.close()
    envs = pickle.loads(m["env.pkl"])
    monitor = VecMonitor(envs["raw"])
    for k, v in envs["monitor"].items():
        setattr(monitor, k, v)
    venv = envs["normalize"]
    venv.set_venv(monitor)
    # force_reset=False keeps the saved last observation: SB3 would otherwise reset the
    # environments, and the run would part from the uninterrupted one.
    model = type(run.model).load(io.BytesIO(m["model.zip"]), env=venv, device="cpu", force_reset=False)
    if "replay_buffer.pkl" in m:
        model.load_replay_buffer(io.BytesIO(m["replay_buffer.pkl"]))
    for name, data in m.items():
        if name.startswith("kept/"):
            (kept_dir / name.removeprefix("kept/")).write_bytes(data)
    # Last: loading seeds the generators again (SB3's _setup_model).
    rng = pickle.loads(m["rng.pkl"])
    torch.set_rng_state(rng["torch"])
    np.random.set_state(rng["numpy"])
    random.setstate(rng["random"])
    model.action_space.np_random.bit_generator.state = rng["action_space"]
    return model, venv
