"""Learned controllers as numpy-only policies (``--policy learned:PATH``).

A trained actor is exported (by :func:`hopper_env.sb3.export_actor`) as one ``.npz``
file: the weights of a small MLP, and a JSON header under the key ``header`` that says
how to run it: the observation normalisation, the layers and their activations, how
the network's output becomes an action of the training action space (SB3's clipping
or tanh squashing and rescaling into the Box), and the environment it acts in
(:class:`EnvSpec`: action mode, version, residual base and scale), which the harness
builds from the policy's attributes. The environment computes a residual's setting
itself (in Rust), so running an actor needs numpy only, never torch. See
docs/harness.md, Learned controllers.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import safe_read, strict_json
from ._core import OBS3D_DIM, OBS_DIM
from .bench.seeds import seed_set

#: The observation sizes an actor may take: the planar environment's and the 3-D one's
#: (docs/environment3d.md, Observation).
INPUT_SIZES = (OBS_DIM, OBS3D_DIM)

#: Format tag of an exported actor.
FILE_FORMAT = "hopper_env.learned/2"
#: The first format: a residual the policy computed itself, on environment v0.
OLD_FILE_FORMATS = ("hopper_env.learned/1",)
#: Activations an exported layer may name, as numpy functions.
ACTIVATIONS: dict[str, Callable[[NDArray[np.float64]], NDArray[np.float64]]] = {
    "identity": lambda x: x,
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0),
    "elu": lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0.0))),
    "leaky_relu": lambda x: np.where(x > 0, x, 0.01 * x),
}
#: Ways the network's output is put into the action Box, as SB3 does in ``predict``.
SQUASHES = ("clip", "tanh")
#: The environment's action modes (docs/environment.md, Action).
ACTION_MODES = ("metres", "normalized", "residual")
ENV_VERSIONS = (0, 1)


@dataclasses.dataclass(frozen=True)
class EnvSpec:
    """The environment an actor was trained in and is scored in: its `action_mode`,
    `env_version` and, in the residual mode, `residual_base` and `residual_scale` (m
    per unit action); None in the other modes. These are the attributes the harness
    reads off a policy (docs/harness.md, Action mode)."""

    action_mode: str = "metres"
    env_version: int = 1
    residual_base: str | None = None
    residual_scale: float | None = None

    def __post_init__(self) -> None:
        if self.action_mode not in ACTION_MODES:
            raise ValueError(f"field 'action_mode' must be one of {', '.join(ACTION_MODES)}, got {self.action_mode!r}")
        if isinstance(self.env_version, bool) or self.env_version not in ENV_VERSIONS:
            raise ValueError(f"field 'env_version' must be one of {list(ENV_VERSIONS)}, got {self.env_version!r}")
        if self.action_mode != "residual":
            if self.residual_base is not None or self.residual_scale is not None:
                mode = self.action_mode
                raise ValueError(f"fields 'residual_base' and 'residual_scale' must be null in the {mode} mode")
            return
        from . import baselines

        # The oracles need the simulator, so they cannot be a base (docs/environment.md, Action).
        names = [n for n in baselines.NAMES if n not in baselines.ENV_NAMES]
        if self.residual_base not in names:
            raise ValueError(
                f"field 'residual_base' must be an observation baseline ({', '.join(names)}), "
                f"got {self.residual_base!r}"
            )
        scale = self.residual_scale
        if not (
            isinstance(scale, (int, float)) and not isinstance(scale, bool) and math.isfinite(scale) and 0 < scale <= 1
        ):
            raise ValueError(f"field 'residual_scale' must be in (0, 1] m, got {scale!r}")

    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of the single and the vector environment."""
        out: dict[str, Any] = {"action_mode": self.action_mode, "env_version": self.env_version}
        if self.action_mode == "residual":
            out.update(residual_base=self.residual_base, residual_scale=self.residual_scale)
        return out

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, doc: Any) -> EnvSpec:
        if not isinstance(doc, Mapping) or "action_mode" not in doc or "env_version" not in doc:
            raise ValueError("field 'env' must be an object with 'action_mode' and 'env_version'")
        unknown = set(doc) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ValueError(f"field 'env' has unknown keys {sorted(unknown)}")
        return cls(**doc)


class ObsNorm:
    """VecNormalize's observation normalisation with frozen statistics: the header's
    ``obs_norm`` (``mean``, ``var``, ``epsilon``, ``clip``), or None for none."""

    def __init__(self, doc: Mapping[str, Any] | None, dim: int = OBS_DIM) -> None:
        self.doc = None if doc is None else dict(doc)
        self.dim = dim
        if doc is None:
            self._mean, self._std, self._clip = np.zeros(dim), np.ones(dim), math.inf
            return
        self._mean = np.asarray(doc["mean"], np.float64)
        self._std = np.sqrt(np.asarray(doc["var"], np.float64) + float(doc["epsilon"]))
        self._clip = float(doc["clip"])
        if self._mean.shape != (dim,) or self._std.shape != (dim,) or not np.all(np.isfinite(self._std)):
            raise ValueError(f"field 'obs_norm' must hold {dim} finite means and variances")

    def __call__(self, obs: NDArray[Any]) -> NDArray[np.float32]:
        x = np.asarray(obs, dtype=np.float64)
        if x.size % self.dim or (x.ndim > 1 and x.shape[-1] != self.dim):
            plant = "the 3-D plant's" if self.dim == OBS3D_DIM else "the planar plant's"
            raise ValueError(f"the actor takes {self.dim} observation entries ({plant}), got shape {x.shape}")
        x = x.reshape(-1, self.dim)
        # As VecNormalize: the normalised observation is float32 before the network.
        return np.clip((x - self._mean) / self._std, -self._clip, self._clip).astype(np.float32)


class Actor:
    """An exported actor: obs -> action of the training action space.

    ``action(obs)`` is what SB3's ``model.predict(obs, deterministic=True)`` returns on
    the (normalised) observation; ``__call__(obs)`` is the harness policy (one
    observation, the action in the declared `action_mode`, which the environment
    turns into the setting). The attributes `action_mode`, `env_version`,
    `residual_base`, `residual_scale` (the header's ``env``) and `train_seeds` tell the
    harness which environment to build and which seeds to refuse.
    """

    needs_env = False

    def __init__(
        self,
        header: Mapping[str, Any],
        weights: Sequence[tuple[NDArray[np.float32], NDArray[np.float32]]],
        name: str = "",
    ) -> None:
        self.header = dict(header)
        self.name = name
        self._layers = [(np.asarray(w, np.float64), np.asarray(b, np.float64)) for w, b in weights]
        self._acts = [ACTIVATIONS[a] for a in header["activations"]]
        #: Observation entries the actor takes: 16 (planar) or 23 (the 3-D plant).
        self.obs_dim = int(np.shape(weights[0][0])[1])
        self.obs_norm = ObsNorm(header.get("obs_norm"), self.obs_dim)
        self._squash = header["squash"]
        self._low = np.asarray(header["action_low"], np.float64)
        self._high = np.asarray(header["action_high"], np.float64)
        self.env = EnvSpec.from_json(header["env"])
        self.action_mode = self.env.action_mode
        self.env_version = self.env.env_version
        self.residual_base = self.env.residual_base
        self.residual_scale = self.env.residual_scale
        self.train_seeds = seed_set(header.get("train_seeds", []), "train_seeds")

    def action(self, obs: NDArray[Any]) -> NDArray[np.float64]:
        """Deterministic actions of the training action space, shape (n, 1)."""
        h = np.asarray(self.obs_norm(obs), np.float64)
        for (w, b), act in zip(self._layers, self._acts):
            h = act(h @ w.T + b)
        if self._squash == "tanh":
            return self._low + 0.5 * (np.tanh(h) + 1.0) * (self._high - self._low)
        return np.asarray(np.clip(h, self._low, self._high), np.float64)

    def __call__(self, obs: Any) -> float:
        return float(self.action(np.asarray(obs, dtype=np.float32))[0, 0])

    def reset(self) -> None:
        """Stateless: nothing to reset."""

    def __repr__(self) -> str:
        return f"learned.Actor({self.name!r}, {self.header.get('algorithm')}, env={self.env.to_json()})"


def save(path: str | Path, header: Mapping[str, Any], weights: Sequence[tuple[NDArray[Any], NDArray[Any]]]) -> None:
    """Writes an actor file: `weights` as (W, b) pairs (W of shape (out, in)), the
    header as JSON with the layer sizes added."""
    doc = dict(header)
    doc["format"] = FILE_FORMAT
    doc["layer_sizes"] = [int(np.shape(weights[0][0])[1])] + [int(np.shape(w)[0]) for w, _ in weights]
    arrays: dict[str, NDArray[Any]] = {"header": np.array(json.dumps(doc, allow_nan=False))}
    for i, (w, b) in enumerate(weights):
        arrays[f"w{i}"] = np.asarray(w, np.float32)
        arrays[f"b{i}"] = np.asarray(b, np.float32)
    with open(path, "wb") as f:
        np.savez(f, **arrays)  # type: ignore[arg-type]


#: Largest uncompressed entry of an actor file read (docs/harness.md, Learned
#: controllers): far above an MLP of a few hundred units a layer (64 x 64 float32 is
#: 16 KiB), far below what a hostile file could make numpy allocate.
ENTRY_BYTES_MAX = 64 * 2**20


class _Npz:
    """An ``.npz`` file read entry by entry: only the entries asked for are
    decompressed, each bounded by `ENTRY_BYTES_MAX` and by its own ``.npy`` header
    (checked before anything is allocated); never a pickle."""

    def __init__(self, p: Path) -> None:
        import zipfile

        self.p = p
        self._f = safe_read.open_regular(p, "learned actor file", safe_read.ACTOR_BYTES_MAX)
        try:
            self._zip = zipfile.ZipFile(self._f)
        except OSError as e:
            self._f.close()
            raise ValueError(f"cannot read learned actor file {p}: {e.strerror or e}") from None
        except zipfile.BadZipFile:
            self._f.close()
            raise ValueError(f"learned actor file {p} is not a numpy .npz file (not a zip archive)") from None
        self.files = {n[: -len(".npy")] for n in self._zip.namelist() if n.endswith(".npy")}

    def __getitem__(self, key: str) -> NDArray[Any]:
        import io
        import zipfile

        if key not in self.files:
            raise KeyError(key)
        info = self._zip.getinfo(f"{key}.npy")
        if info.file_size > ENTRY_BYTES_MAX:
            raise ValueError(f"entry '{key}' is {info.file_size} bytes, more than {ENTRY_BYTES_MAX}")
        try:
            data = io.BytesIO(self._zip.read(info))
            version = np.lib.format.read_magic(data)
            fmt = np.lib.format
            read_header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
            shape, _, dtype = read_header(data)
            if dtype.hasobject or math.prod(shape) * dtype.itemsize > len(data.getbuffer()) - data.tell():
                raise ValueError(f"entry '{key}' has a malformed header ({dtype}, shape {shape})")
            data.seek(0)
            return np.asarray(np.lib.format.read_array(data, allow_pickle=False))
        except (zipfile.BadZipFile, EOFError, OSError) as e:
            raise ValueError(f"entry '{key}' cannot be read: {e}") from None

    def close(self) -> None:
        self._zip.close()
        self._f.close()


def load(path: str | Path) -> Actor:
    """The actor of an exported ``.npz`` file. A missing or malformed file is a
    ValueError naming the file and the field."""
    p = Path(path)
    z = _Npz(p)
    try:
        return _load(p, z)
    finally:
        z.close()


def _load(p: Path, arrays: _Npz) -> Actor:
    if "header" not in arrays.files:
        raise ValueError(f"learned actor file {p} has no 'header' entry")
    try:
        header = strict_json.loads(str(arrays["header"]))
    except ValueError as e:
        raise ValueError(f"learned actor file {p}: the header is not strict JSON: {e}") from None
    if isinstance(header, dict) and header.get("format") in OLD_FILE_FORMATS:
        raise ValueError(
            f"{p} is a learned actor of the old format '{header['format']}' (a residual the policy computed "
            f"itself, on environment v0), which is no longer read: retrain it with hopper-bench train "
            f"(format '{FILE_FORMAT}')"
        )
    if not isinstance(header, dict) or header.get("format") != FILE_FORMAT:
        raise ValueError(f"{p} is not a learned actor file (field 'format' must be '{FILE_FORMAT}')")
    try:
        sizes = [int(s) for s in header["layer_sizes"]]
        acts = header["activations"]
        if len(acts) != len(sizes) - 1 or any(a not in ACTIVATIONS for a in acts):
            raise ValueError(f"field 'activations' must list one of {', '.join(ACTIVATIONS)} per layer")
        if sizes[0] not in INPUT_SIZES or sizes[-1] != 1:
            raise ValueError(
                f"field 'layer_sizes' must run from {OBS_DIM} (planar) or {OBS3D_DIM} (3-D) inputs "
                f"to 1 output, got {sizes}"
            )
        if header["squash"] not in SQUASHES:
            raise ValueError(f"field 'squash' must be one of {', '.join(SQUASHES)}")
        weights = []
        for i in range(len(sizes) - 1):
            w, b = arrays[f"w{i}"], arrays[f"b{i}"]
            if w.shape != (sizes[i + 1], sizes[i]) or b.shape != (sizes[i + 1],):
                raise ValueError(f"weights w{i}/b{i} have shapes {w.shape}/{b.shape}, not layer {i}'s")
            if not (np.all(np.isfinite(w)) and np.all(np.isfinite(b))):
                raise ValueError(f"weights w{i}/b{i} are not finite")
            weights.append((w, b))
        return Actor(header, weights, name=p.stem)
    except KeyError as e:
        raise ValueError(f"learned actor file {p}: missing field {e}") from None
    except (TypeError, ValueError) as e:
        raise ValueError(f"learned actor file {p}: {e}") from None
