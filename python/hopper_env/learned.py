"""Learned controllers as numpy-only policies (``--policy learned:PATH``).

A trained actor is exported (by :func:`hopper_env.sb3.export_actor`) as one ``.npz``
file: the weights of a small MLP, and a JSON header under the key ``header`` that says
how to run it: the observation normalisation, the layers and their activations, how
the network's output becomes an action of the training action space (SB3's clipping
or tanh squashing and rescaling into the Box), and how that action becomes the leg
setting (:class:`ActionMapping`). Running it needs numpy and the package's Rust
baselines only, never torch. See docs/harness.md, Learned controllers.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._core import OBS_DIM

#: Default bounds of a residual setting: the shipped scenarios' action box, m.
L_SET_MIN = 0.15
L_SET_MAX = 0.285
#: Format tag of an exported actor.
FILE_FORMAT = "hopper_env.learned/1"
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
#: How the action becomes the setting: the environment's own modes, or a residual on a
#: baseline computed by the policy itself.
MAPPING_MODES = ("metres", "normalized", "residual")


class ActionMapping:
    """From an action of the training action space to what the harness receives.

    - ``metres`` / ``normalized``: the action is passed on; the policy declares that
      action mode (docs/environment.md, Action).
    - ``residual``: L_set = base(obs) + scale * clip(a, -1, 1), clipped to
      [low, high] m, with `base` a baseline name (``exact_td_1d``); the policy returns
      metres. a = 0 is the baseline itself.
    """

    def __init__(
        self,
        mode: str = "residual",
        base: str | None = "exact_td_1d",
        scale: float = 0.005,
        low: float = 0.15,
        high: float = 0.285,
    ) -> None:
        if mode not in MAPPING_MODES:
            raise ValueError(f"action mapping mode must be one of {', '.join(MAPPING_MODES)}, got {mode!r}")
        self.mode = mode
        self.base_name = base if mode == "residual" else None
        self.scale = float(scale)
        self.low = float(low)
        self.high = float(high)
        if mode == "residual":
            if not (math.isfinite(self.scale) and 0 < self.scale <= 0.135):
                raise ValueError(f"residual scale must be in (0, 0.135] m, got {scale!r}")
            if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
                raise ValueError(f"residual bounds must be finite with low < high, got [{low!r}, {high!r}]")
            from . import baselines

            if base not in baselines.NAMES or base == "oracle":
                raise ValueError(f"residual base must be an observation baseline, got {base!r}")
            self._base = baselines.make(base)

    @property
    def env_action_mode(self) -> str:
        """The action mode the environment is built in."""
        return "metres" if self.mode == "residual" else self.mode

    def base(self, obs: NDArray[Any]) -> NDArray[np.float64]:
        """The base setting of each row of `obs` (shape (n, OBS_DIM)), m."""
        rows = np.asarray(obs).reshape(-1, OBS_DIM)
        return np.array([float(self._base(r)) for r in rows], dtype=np.float64)

    def __call__(self, obs: NDArray[Any], actions: NDArray[Any]) -> NDArray[np.float64]:
        """The value passed to the environment for each row: shape (n,)."""
        a = np.asarray(actions, dtype=np.float64).reshape(-1)
        if self.mode != "residual":
            return a
        u = self.base(obs) + self.scale * np.clip(a, -1.0, 1.0)
        return np.asarray(np.clip(u, self.low, self.high), dtype=np.float64)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"mode": self.mode}
        if self.mode == "residual":
            out.update(base=self.base_name, scale=self.scale, low=self.low, high=self.high)
        return out

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> ActionMapping:
        if not isinstance(doc, Mapping) or "mode" not in doc:
            raise ValueError("field 'mapping' must be an object with a 'mode'")
        if doc["mode"] != "residual":
            return cls(doc["mode"], None)
        low, high = doc.get("low", L_SET_MIN), doc.get("high", L_SET_MAX)
        return cls("residual", doc.get("base"), doc.get("scale", math.nan), low, high)


class ObsNorm:
    """VecNormalize's observation normalisation with frozen statistics: the header's
    ``obs_norm`` (``mean``, ``var``, ``epsilon``, ``clip``), or None for none."""

    def __init__(self, doc: Mapping[str, Any] | None) -> None:
        self.doc = None if doc is None else dict(doc)
        if doc is None:
            self._mean, self._std, self._clip = np.zeros(OBS_DIM), np.ones(OBS_DIM), math.inf
            return
        self._mean = np.asarray(doc["mean"], np.float64)
        self._std = np.sqrt(np.asarray(doc["var"], np.float64) + float(doc["epsilon"]))
        self._clip = float(doc["clip"])
        if self._mean.shape != (OBS_DIM,) or self._std.shape != (OBS_DIM,) or not np.all(np.isfinite(self._std)):
            raise ValueError(f"field 'obs_norm' must hold {OBS_DIM} finite means and variances")

    def __call__(self, obs: NDArray[Any]) -> NDArray[np.float32]:
        x = np.asarray(obs, dtype=np.float64).reshape(-1, OBS_DIM)
        # As VecNormalize: the normalised observation is float32 before the network.
        return np.clip((x - self._mean) / self._std, -self._clip, self._clip).astype(np.float32)


class Actor:
    """An exported actor: obs -> action of the training action space -> setting.

    ``action(obs)`` is what SB3's ``model.predict(obs, deterministic=True)`` returns on
    the (normalised) observation; ``__call__(obs)`` is the harness policy (one
    observation, the setting in the declared `action_mode`).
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
        self.obs_norm = ObsNorm(header.get("obs_norm"))
        self._squash = header["squash"]
        self._low = np.asarray(header["action_low"], np.float64)
        self._high = np.asarray(header["action_high"], np.float64)
        self.mapping = ActionMapping.from_json(header["mapping"])
        self.action_mode = self.mapping.env_action_mode
        self.train_seeds = frozenset(int(s) for s in header.get("train_seeds", ()))

    def action(self, obs: NDArray[Any]) -> NDArray[np.float64]:
        """Deterministic actions of the training action space, shape (n, 1)."""
        h = np.asarray(self.obs_norm(obs), np.float64)
        for (w, b), act in zip(self._layers, self._acts):
            h = act(h @ w.T + b)
        if self._squash == "tanh":
            return self._low + 0.5 * (np.tanh(h) + 1.0) * (self._high - self._low)
        return np.asarray(np.clip(h, self._low, self._high), np.float64)

    def settings(self, obs: NDArray[Any]) -> NDArray[np.float64]:
        """What the harness passes to the environment for each row of `obs`."""
        x = np.asarray(obs).reshape(-1, OBS_DIM)
        return self.mapping(x, self.action(x))

    def __call__(self, obs: Any) -> float:
        return float(self.settings(np.asarray(obs, dtype=np.float32))[0])

    def reset(self) -> None:
        """Stateless: nothing to reset."""

    def __repr__(self) -> str:
        return f"learned.Actor({self.name!r}, {self.header.get('algorithm')}, mapping={self.mapping.to_json()})"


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


def load(path: str | Path) -> Actor:
    """The actor of an exported ``.npz`` file. A missing or malformed file is a
    ValueError naming the file and the field."""
    p = Path(path)
    try:
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except OSError as e:
        raise ValueError(f"cannot read learned actor file {p}: {e.strerror or e}") from None
    except ValueError as e:
        raise ValueError(f"learned actor file {p} is not a numpy .npz file: {e}") from None
    if "header" not in arrays:
        raise ValueError(f"learned actor file {p} has no 'header' entry")
    try:
        header = json.loads(str(arrays["header"]))
    except json.JSONDecodeError as e:
        raise ValueError(f"learned actor file {p}: the header is not JSON: {e}") from None
    if not isinstance(header, dict) or header.get("format") != FILE_FORMAT:
        raise ValueError(f"{p} is not a learned actor file (field 'format' must be '{FILE_FORMAT}')")
    try:
        sizes = [int(s) for s in header["layer_sizes"]]
        acts = header["activations"]
        if len(acts) != len(sizes) - 1 or any(a not in ACTIVATIONS for a in acts):
            raise ValueError(f"field 'activations' must list one of {', '.join(ACTIVATIONS)} per layer")
        if sizes[0] != OBS_DIM or sizes[-1] != 1:
            raise ValueError(f"field 'layer_sizes' must run from {OBS_DIM} inputs to 1 output, got {sizes}")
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
