"""stable-baselines3 on the native vector environment (``pip install 'hopper_env[rl]'``).

:class:`HopperVecEnv` is an SB3 ``VecEnv`` over one or more
:class:`hopper_env.VectorPneumaticHopperEnv` (one per scenario, concatenated). The
native environment autoresets on the next step (gymnasium's mode); SB3 expects the
reset in the same step. So a sub-environment whose episode ends is reset at once
(``reset`` with a mask, which drops the pending autoreset), its final observation goes
to ``infos[i]["terminal_observation"]``, and ``infos[i]["TimeLimit.truncated"]`` is
True when the scenario's hop count ended it without a failure. The transitions are
those of single environments built with the same arguments (version, action mode,
residual base and scale), reset with the same seeds and stepped by hand.

:func:`export_actor` writes a trained PPO, SAC or TD3 actor as a numpy-only file for
:mod:`hopper_env.learned`. See docs/harness.md, Learned controllers.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from . import learned, safe_read
from .scenarios import ScenarioLike, scenario_json, scenario_model
from .vector import VectorPneumaticHopperEnv
from .vector3d import VectorPneumaticHopper3DEnv
from .wrappers import OBS_CLIP, TRAIN_REWARD_SCALE

#: Per-step info entries copied into SB3's list of info dicts.
INFO_KEYS = ("hop", "error", "apex_height", "target_height", "action_applied", "action_clipped", "failure")


def training_vec_env(
    scenarios: ScenarioLike | Sequence[ScenarioLike],
    n_envs: int,
    seed: int,
    reward_scale: float = TRAIN_REWARD_SCALE,
    **env_kwargs: Any,
) -> Any:
    """The vector environment ``hopper-bench train`` learns in, built as it builds it:
    a :class:`HopperVecEnv` (rewards times `reward_scale`, env i seeded `seed` + i) in
    SB3's ``VecMonitor`` and ``VecNormalize`` (observations normalised by running
    statistics and clipped to ±`OBS_CLIP`, rewards not normalised). `env_kwargs` go to
    the environment (``action_mode``, ``env_version``, ``residual_base``, ...). See
    :mod:`hopper_env.wrappers` for why, and docs/harness.md, Your own training code."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    raw = HopperVecEnv(scenarios, n_envs, reward_scale=reward_scale, **env_kwargs)
    raw.seed(seed)
    return VecNormalize(VecMonitor(raw), norm_obs=True, norm_reward=False, clip_obs=OBS_CLIP, gamma=1.0)


def split(n_envs: int, k: int) -> list[int]:
    """`n_envs` sub-environments over `k` scenarios, as evenly as possible, first ones first."""
    if k < 1 or n_envs < k:
        raise ValueError(f"n_envs must be at least the number of scenarios ({k}), got {n_envs}")
    return [n_envs // k + (1 if j < n_envs % k else 0) for j in range(k)]


class HopperVecEnv(VecEnv):  # type: ignore[misc,unused-ignore]
    """An SB3 ``VecEnv`` of `n_envs` hoppers over `scenarios` (split as :func:`split`).

    `action_mode` and `env_kwargs` (``env_version``, ``lost_hop_cost``,
    ``residual_base``, ``residual_scale``) are those of
    :class:`hopper_env.VectorPneumaticHopperEnv`; the action space is the
    environment's (``Box(-1, 1, (1,))`` in the normalized and residual modes). Rewards
    are multiplied by `reward_scale` (the info keeps metres). ``infos[i]`` holds the
    step's `INFO_KEYS` besides SB3's two entries.
    """

    def __init__(
        self,
        scenarios: ScenarioLike | Sequence[ScenarioLike],
        n_envs: int = 8,
        action_mode: str = "metres",
        reward_scale: float = 1.0,
        num_threads: int | None = None,
        **env_kwargs: Any,
    ) -> None:
        names: list[Any] = [scenarios] if isinstance(scenarios, (str, Path, dict)) else list(scenarios)  # type: ignore[arg-type]
        counts = split(int(n_envs), len(names))
        # 3-D scenarios train on the 3-D plant (docs/environment3d.md); one plant per VecEnv.
        models = {scenario_model(scenario_json(sc)) for sc in names}
        if len(models) > 1:
            raise ValueError("planar and 3-D scenarios cannot share one VecEnv (their observations differ)")
        make: Any = VectorPneumaticHopper3DEnv if models == {"3d"} else VectorPneumaticHopperEnv
        self.venvs = [
            make(c, scenario=sc, action_mode=action_mode, num_threads=num_threads, **env_kwargs)
            for sc, c in zip(names, counts)
        ]
        self._slices = []
        start = 0
        for c in counts:
            self._slices.append(slice(start, start + c))
            start += c
        obs_space = self.venvs[0].single_observation_space
        act_space = self.venvs[0].single_action_space
        for v in self.venvs[1:]:
            if v.single_action_space != act_space:
                raise ValueError("scenarios with different action bounds cannot share one VecEnv")
        self.render_mode: str | None = None  # read by VecEnv.__init__ through get_attr
        super().__init__(int(n_envs), obs_space, act_space)
        self.reward_scale = float(reward_scale)
        self._obs: NDArray[np.float32] = np.zeros((self.num_envs, obs_space.shape[0]), dtype=np.float32)
        self._actions: NDArray[Any] | None = None
        self._started = False

    # --- VecEnv API -------------------------------------------------------------------

    def reset(self) -> NDArray[np.float32]:
        seeds = list(self._seeds)
        for v, s in zip(self.venvs, self._slices):
            block = seeds[s]
            self._obs[s] = v.reset(seed=None if all(x is None for x in block) else block)[0]
        self._reset_seeds()
        self._reset_options()
        self._started = True
        out: NDArray[np.float32] = self._obs.copy()
        return out

    def step_async(self, actions: NDArray[Any]) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_], list[dict[str, Any]]]:
        if self._actions is None or not self._started:
            raise RuntimeError("step_wait() before reset() and step_async()")
        sent = self._actions.reshape(self.num_envs, -1)
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for v, s in zip(self.venvs, self._slices):
            obs, rew, term, trunc, info = v.step(np.asarray(sent[s], dtype=np.float64).reshape(-1))
            done = term | trunc
            rewards[s] = rew * self.reward_scale
            dones[s] = done
            for j, i in enumerate(range(s.start, s.stop)):
                d = {k: info[k][j].item() for k in INFO_KEYS if k in info}
                if "failure" in d:
                    d["failure"] = d["failure"] or None
                # As SB3's DummyVecEnv: on every step, True for a time-limit end only.
                d["TimeLimit.truncated"] = bool(trunc[j] and not term[j])
                if done[j]:
                    d["terminal_observation"] = obs[j].copy()
                infos[i] = d
            if done.any():
                obs = obs.copy()
                obs[done] = v.reset(options={"reset_mask": done})[0][done]
            self._obs[s] = obs
        self._actions = None
        return self._obs.copy(), rewards, dones, infos

    def close(self) -> None:
        for v in self.venvs:
            v.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any) -> list[Any]:
        raise AttributeError(f"HopperVecEnv has no per-environment method {method_name!r}")

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def _indices(self, indices: Any) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)


def _activation(module: Any) -> str:
    import torch.nn as nn

    names = {nn.Tanh: "tanh", nn.ReLU: "relu", nn.ELU: "elu", nn.LeakyReLU: "leaky_relu", nn.Identity: "identity"}
    for cls, name in names.items():
        if type(module) is cls:
            if cls is nn.LeakyReLU and getattr(module, "negative_slope", None) != 0.01:
                break
            return name
    raise ValueError(f"cannot export activation {type(module).__name__}")


def _mlp(modules: Iterable[Any]) -> tuple[list[tuple[NDArray[Any], NDArray[Any]]], list[str]]:
    """(W, b) pairs and the activation after each Linear of a Sequential."""
    import torch.nn as nn

    weights: list[tuple[NDArray[Any], NDArray[Any]]] = []
    acts: list[str] = []
    for m in modules:
        if isinstance(m, nn.Linear):
            weights.append((m.weight.detach().cpu().numpy().copy(), m.bias.detach().cpu().numpy().copy()))
            acts.append("identity")
        elif isinstance(m, nn.Sequential):
            w, a = _mlp(m)
            weights += w
            acts += a
        else:
            if not acts or acts[-1] != "identity":
                raise ValueError(f"cannot export {type(m).__name__} here")
            acts[-1] = _activation(m)
    return weights, acts


def actor_layers(model: Any) -> tuple[list[tuple[NDArray[Any], NDArray[Any]]], list[str], str]:
    """The deterministic actor of a PPO, SAC or TD3 MlpPolicy: layers, activations, squash."""
    from stable_baselines3 import PPO, SAC, TD3
    from stable_baselines3.common.torch_layers import FlattenExtractor

    if isinstance(model, TD3):
        td3_actor = model.actor
        if not isinstance(td3_actor.features_extractor, FlattenExtractor):
            raise ValueError("export supports TD3 MlpPolicy")
        w, a = _mlp(td3_actor.mu)
        # The network ends in tanh, which the header's squash applies, rescaled into the Box.
        if a[-1] != "tanh":
            raise ValueError("export supports a TD3 actor that ends in tanh")
        return w, [*a[:-1], "identity"], "tanh"

    if isinstance(model, SAC):
        actor = model.actor
        if not isinstance(actor.features_extractor, FlattenExtractor) or getattr(actor, "use_sde", False):
            raise ValueError("export supports SAC MlpPolicy without gSDE")
        w, a = _mlp([*actor.latent_pi, actor.mu])
        return w, a, "tanh"
    if isinstance(model, PPO):
        pol = model.policy
        if not isinstance(pol.pi_features_extractor, FlattenExtractor) or pol.use_sde or pol.squash_output:
            raise ValueError("export supports PPO MlpPolicy with a Gaussian action, without gSDE")
        w, a = _mlp([*pol.mlp_extractor.policy_net, pol.action_net])
        return w, a, "clip"
    raise ValueError(f"export supports PPO, SAC and TD3, not {type(model).__name__}")


def export_actor(
    model: Any,
    path: str | Path,
    env: learned.EnvSpec,
    vecnormalize: Any = None,
    extra: dict[str, Any] | None = None,
) -> None:
    """Writes `model`'s deterministic actor (PPO: the Gaussian mean clipped into the
    Box; SAC: the tanh-squashed mean rescaled into the Box; TD3: its tanh output
    rescaled into the Box) with `vecnormalize`'s
    observation statistics (a ``VecNormalize``, or None) and the environment it acts
    in (`env`, which the harness builds for it) as a ``learned`` file."""
    weights, acts, squash = actor_layers(model)
    space = model.action_space
    header: dict[str, Any] = {
        "algorithm": type(model).__name__,
        "activations": acts,
        "squash": squash,
        "action_low": [float(x) for x in np.asarray(space.low).reshape(-1)],
        "action_high": [float(x) for x in np.asarray(space.high).reshape(-1)],
        "env": env.to_json(),
        "obs_norm": None,
    }
    header["obs_norm"] = obs_norm_doc(vecnormalize)
    header.update(extra or {})
    learned.save(path, header, weights)


def obs_norm_doc(vecnormalize: Any) -> dict[str, Any] | None:
    """A ``VecNormalize``'s current observation statistics as ``learned.ObsNorm``
    reads them (None without one, or one that does not normalise observations)."""
    if vecnormalize is None or not vecnormalize.norm_obs:
        return None
    rms = vecnormalize.obs_rms
    return {
        "mean": [float(x) for x in rms.mean],
        "var": [float(x) for x in rms.var],
        "epsilon": float(vecnormalize.epsilon),
        "clip": float(vecnormalize.clip_obs),
    }


_MODELS: dict[str, Any] = {}


class SB3Policy:
    """An SB3 ``model.zip`` as a harness policy: ``model.predict(obs, deterministic=True)``.

    The model is loaded once per process and cached by path, so that a scoring worker
    that runs many episodes pays torch's import and the load once; loading sets
    torch to one thread in the process (``torch.set_num_threads(1)``). Beside the zip, a
    ``train.json`` of ``hopper-bench train`` (if present) gives the environment
    (``env``: action mode, version, residual base and scale, declared as attributes as
    by :class:`hopper_env.learned.Actor`), the observation statistics (``obs_norm``)
    and the training seeds; without one it declares nothing, and the harness builds
    the environment the user names (``--action-mode``; default metres, v0).
    """

    needs_env = False

    def __init__(self, path: str | Path) -> None:
        from . import strict_json
        from .bench.seeds import seed_set

        p = Path(path)
        key = str(p.resolve())
        if key not in _MODELS:
            _MODELS[key] = _load_model(p)
        self.model = _MODELS[key]
        meta: dict[str, Any] = {}
        train_json = p.with_name("train.json")
        # exists(), not is_file(): a train.json that is a FIFO or a directory is refused
        # by the read, not taken for an absent one.
        if train_json.exists():
            text = safe_read.read_text(train_json, "train.json", safe_read.PARAMS_BYTES_MAX)
            try:
                meta = strict_json.loads(text)
            except ValueError as e:
                raise ValueError(f"{train_json} is not strict JSON: {e}") from None
            if not isinstance(meta, dict):
                raise ValueError(f"{train_json} must hold a JSON object")
        self._norm = learned.ObsNorm(meta.get("obs_norm"))
        if "mapping" in meta and "env" not in meta:
            raise ValueError(
                f"{train_json} is of an older hopper-bench train (a residual the policy computed itself, "
                "on environment v0), which is no longer read: retrain the model"
            )
        if meta:
            try:
                env = learned.EnvSpec.from_json(meta.get("env"))
            except (TypeError, ValueError) as e:
                raise ValueError(f"{train_json}: {e}") from None
            self.action_mode = env.action_mode
            self.env_version = env.env_version
            self.residual_base = env.residual_base
            self.residual_scale = env.residual_scale
        # Without a train.json the model declares nothing, so it is scored in the mode
        # the user names (--action-mode), else metres on v0, as any undeclared policy.
        try:
            self.train_seeds = seed_set(meta.get("train_seeds", []), "train_seeds")
        except ValueError as e:
            raise ValueError(f"{train_json}: {e}") from None

    def __call__(self, obs: Any) -> float:
        x = np.asarray(obs, dtype=np.float32).reshape(1, -1)
        a, _ = self.model.predict(self._norm(x), deterministic=True)
        return float(np.asarray(a).reshape(-1)[0])

    def reset(self) -> None:
        """Stateless: nothing to reset."""


def _load_model(p: Path) -> Any:
    import torch
    from stable_baselines3 import PPO, SAC, TD3

    # One torch thread: the harness scores in one worker process per core, and a
    # one-observation forward pass of a small network gains nothing from more, while
    # torch's default (a thread per core in each worker) oversubscribes the cores.
    torch.set_num_threads(1)

    # Read once, checked as every input file (docs/harness.md, Guarantees), then
    # handed to each algorithm in turn.
    data = safe_read.read_bytes(p, "SB3 model", safe_read.SB3_BYTES_MAX)
    last: Exception | None = None
    for cls in (PPO, SAC, TD3):
        try:
            return cls.load(io.BytesIO(data), device="cpu")
        except Exception as e:  # noqa: BLE001 - try the other algorithm; report the last error
            last = e
    raise ValueError(f"cannot load SB3 model {p} as PPO, SAC or TD3: {last}")
