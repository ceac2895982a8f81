"""Learned controllers: the SB3 adapter, ``hopper-bench train``, the numpy export and
the ``learned:`` / ``sb3:`` policies (docs/harness.md, Learned controllers)."""

from __future__ import annotations

import csv
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import DummyVecEnv, VecCheckNan, VecNormalize

from hopper_env import PneumaticHopperEnv, learned, sb3
from hopper_env.bench import output
from hopper_env.bench.cli import main
from hopper_env.bench.policies import resolve_policy
from hopper_env.bench.referee import run_episode

# vertical_short with sensor and actuator noise and drop jitter: every reset and step
# draws from the RNG, so the streams across resets are exercised.
NOISY_SHORT: dict[str, Any] = {
    "name": "noisy_short",
    "initial": {"y0": 0.55, "xdot0": 0.0, "y0_jitter": 0.03},
    "profile": [{"hops": 8, "y_d": 0.5, "xdot_d": 0.0}, {"hops": 6, "y_d": 0.56, "xdot_d": 0.0}],
    "noise": {"height": 0.002, "speed": 0.01, "action": 0.002},
    "skip_hops": 2,
}


#: Environment v1 in the residual mode, as `hopper-bench train` builds it by default.
RESIDUAL_V1 = learned.EnvSpec("residual", 1, "exact_td_1d", 0.002)


def _hand_rollout(scenarios: list[Any], counts: list[int], seed: int, actions: np.ndarray, **kw: Any) -> list[Any]:
    """SB3's same-step-reset semantics by hand on single environments: reset on done,
    the final observation kept apart."""
    envs = [PneumaticHopperEnv(scenario=sc, **kw) for sc, c in zip(scenarios, counts) for _ in range(c)]
    obs = np.array([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])
    out = [obs.copy()]
    for a in actions:
        step = []
        for i, e in enumerate(envs):
            o, r, term, trunc, _ = e.step(a[i])
            final = None
            if term or trunc:
                final = o
                o, _ = e.reset()
            obs[i] = o
            step.append((r, term or trunc, final, bool(trunc and not term)))
        out.append((obs.copy(), step))
    return out


@pytest.mark.parametrize(
    ("kw", "low", "high"),
    [
        ({}, 0.15, 0.285),  # v0, metres: settings across the whole range
        # v1, residual on exact_td_1d (computed by the environment), actions past +-1
        # that it clips; a scale this large makes some hops fail.
        ({"env_version": 1, "action_mode": "residual", "residual_scale": 0.08}, -1.5, 1.5),
    ],
)
def test_adapter_transitions_equal_single_envs_stepped_by_hand(kw: dict[str, Any], low: float, high: float) -> None:
    scenarios: list[Any] = ["vertical_short", NOISY_SHORT]
    venv = sb3.HopperVecEnv(scenarios, n_envs=5, **kw)  # 3 + 2
    venv.seed(100)
    rng = np.random.default_rng(0)
    # Some hops fail, so episodes end both ways.
    actions = rng.uniform(low, high, size=(70, 5, 1)).astype(np.float32)
    actions[:, 0] = 0.27 if not kw else 0.0  # one environment that survives to its truncation
    hand = _hand_rollout(scenarios, [3, 2], 100, actions, **kw)
    checked = VecCheckNan(venv, raise_exception=True)
    obs = checked.reset()
    np.testing.assert_array_equal(obs, hand[0])
    ends = {"terminated": 0, "truncated": 0}
    for a, (h_obs, h_step) in zip(actions, hand[1:]):
        obs, rew, done, infos = checked.step(a)
        np.testing.assert_array_equal(obs, h_obs)
        for i, (r, d, final, tl) in enumerate(h_step):
            assert rew[i] == np.float32(r) and done[i] == d
            if d:
                np.testing.assert_array_equal(infos[i]["terminal_observation"], final)
                assert infos[i]["TimeLimit.truncated"] == tl
                ends["truncated" if tl else "terminated"] += 1
            else:
                assert "terminal_observation" not in infos[i]
    assert ends["terminated"] > 0 and ends["truncated"] > 0


def test_adapter_matches_sb3_dummy_vec_env() -> None:
    # SB3's own reference VecEnv over single environments gives the same transitions.
    venv = sb3.HopperVecEnv([NOISY_SHORT], n_envs=3)
    ref = DummyVecEnv([lambda: PneumaticHopperEnv(scenario=NOISY_SHORT) for _ in range(3)])
    venv.seed(123)
    ref.seed(123)
    np.testing.assert_array_equal(venv.reset(), ref.reset())
    rng = np.random.default_rng(1)
    for _ in range(40):
        a = rng.uniform(0.2, 0.285, size=(3, 1)).astype(np.float32)
        o1, r1, d1, i1 = venv.step(a)
        o2, r2, d2, i2 = ref.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for a_info, b_info in zip(i1, i2):
            assert a_info["TimeLimit.truncated"] == b_info["TimeLimit.truncated"]
            assert ("terminal_observation" in a_info) == ("terminal_observation" in b_info)
            if "terminal_observation" in b_info:
                np.testing.assert_array_equal(a_info["terminal_observation"], b_info["terminal_observation"])


def test_env_spec_checks_its_fields() -> None:
    assert RESIDUAL_V1.env_kwargs() == {
        "action_mode": "residual",
        "env_version": 1,
        "residual_base": "exact_td_1d",
        "residual_scale": 0.002,
    }
    assert learned.EnvSpec.from_json(RESIDUAL_V1.to_json()) == RESIDUAL_V1
    assert learned.EnvSpec("normalized", 1).env_kwargs() == {"action_mode": "normalized", "env_version": 1}
    res = {"action_mode": "residual", "env_version": 1}
    bad: list[tuple[dict[str, Any], str]] = [
        ({**res, "residual_base": "oracle", "residual_scale": 0.002}, "residual_base"),
        ({**res, "residual_base": "exact_td_1d", "residual_scale": 0.0}, "(0, 1]"),
        ({"action_mode": "normalized", "env_version": 1, "residual_scale": 0.002}, "must be null"),
        ({"action_mode": "metres", "env_version": 2}, "env_version"),
        ({"action_mode": "cm", "env_version": 1}, "action_mode"),
        ({"action_mode": "metres"}, "'env' must be an object"),
        ({"action_mode": "metres", "env_version": 1, "scale": 1}, "unknown keys"),
    ]
    for doc, msg in bad:
        with pytest.raises(ValueError, match=re.escape(msg)):
            learned.EnvSpec.from_json(doc)


def _observations(n: int) -> np.ndarray:
    """Real observations of random rollouts, and perturbed copies."""
    venv = sb3.HopperVecEnv(["vertical_short", "lateral_050"], n_envs=4)
    venv.seed(200)
    rows = [venv.reset()]
    rng = np.random.default_rng(2)
    while sum(len(r) for r in rows) < n // 2:
        rows.append(venv.step(rng.uniform(0.24, 0.285, size=(4, 1)).astype(np.float32))[0])
    x = np.concatenate(rows)
    return np.concatenate([x, x * rng.uniform(0.9, 1.1, size=x.shape).astype(np.float32)])[:n]


@pytest.mark.parametrize("algo", [PPO, SAC])
def test_exported_actor_matches_predict(algo: Any, tmp_path: Path) -> None:
    raw = sb3.HopperVecEnv(["vertical_short"], n_envs=2, reward_scale=100.0, **RESIDUAL_V1.env_kwargs())
    raw.seed(100)
    venv = VecNormalize(raw, norm_obs=True, norm_reward=False, gamma=1.0)
    kw: dict[str, Any] = {"n_steps": 64, "batch_size": 64} if algo is PPO else {"learning_starts": 50, "batch_size": 32}
    model = algo("MlpPolicy", venv, seed=100, device="cpu", policy_kwargs={"net_arch": [32, 32]}, **kw)
    model.learn(300)
    path = tmp_path / "actor.npz"
    sb3.export_actor(model, path, RESIDUAL_V1, venv)
    actor = learned.load(path)
    obs = _observations(2000)
    want, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    got = actor.action(obs)
    assert got.shape == want.shape == (len(obs), 1)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)
    # Not a constant: the comparison covers a range of actions.
    assert np.ptp(want) > 1e-3
    assert actor.header["algorithm"] == algo.__name__ and actor.env == RESIDUAL_V1
    assert (actor.action_mode, actor.env_version, actor.residual_base, actor.residual_scale) == (
        "residual",
        1,
        "exact_td_1d",
        0.002,
    )


def test_learned_policy_runs_without_torch(tmp_path: Path) -> None:
    # An actor whose output is 0 everywhere: the environment's residual on exact_td_1d
    # then flies exact_td_1d's own episode, so the harness built the declared env.
    path = tmp_path / "a.npz"
    w = [(np.ones((4, 16), np.float32) * 0.01, np.zeros(4, np.float32)), (np.zeros((1, 4), np.float32), np.zeros(1))]
    header = {
        "activations": ["tanh", "identity"],
        "squash": "clip",
        "action_low": [-1.0],
        "action_high": [1.0],
        "env": RESIDUAL_V1.to_json(),
        "obs_norm": None,
        "train_seeds": [100],
    }
    learned.save(path, header, w)
    code = (
        "import sys\n"
        "from hopper_env.bench.referee import run_episode\n"
        f"r = run_episode('lateral_050', 'learned:{path}', 0)\n"
        "b = run_episode('lateral_050', 'exact_td_1d', 0)\n"
        "assert r.metrics['hops'] == b.metrics['hops'] > 0, r.metrics\n"
        "assert r.metrics['tracking_score_cm'] == b.metrics['tracking_score_cm'], (r.metrics, b.metrics)\n"
        "assert r.action_mode == 'residual'\n"
        "assert 'torch' not in sys.modules and 'stable_baselines3' not in sys.modules\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_malformed_actor_files_are_one_line_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.npz"
    np.savez(bad, header=np.array(json.dumps({"format": "other"})))
    old = tmp_path / "old.npz"
    np.savez(old, header=np.array(json.dumps({"format": "hopper_env.learned/1", "mapping": {"mode": "residual"}})))
    junk = tmp_path / "junk.npz"
    junk.write_text("not a zip")
    cases = ((bad, "field 'format'"), (old, "old format 'hopper_env.learned/1'"), (junk, "not a numpy"))
    for p, msg in (*cases, (tmp_path / "none.npz", "cannot read")):
        argv = ["run", "--scenario", "vertical_short", "--policy", f"learned:{p}", "--out", str(tmp_path / "o")]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert msg in err and len(err.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("train") / "ppo"
    argv = ["train", "--algo", "ppo", "--scenario", "vertical_short", "--scenario", "lateral_050"]
    argv += ["--timesteps", "512", "--n-envs", "2", "--eval-every", "256", "--eval-seeds", "90,91"]
    argv += ["--hyper", "n_steps=128", "--hyper", "batch_size=64", "--quiet", "--out", str(out)]
    assert main(argv) == 0
    return out


def test_train_writes_model_actor_curve_and_provenance(trained: Path) -> None:
    doc = json.loads((trained / "train.json").read_text())
    assert doc["algorithm"] == "PPO" and doc["timesteps"] == 512 and doc["seed"] == 100
    assert doc["env_seeds"] == [100, 101]
    # The best evaluated actor is kept, so the evaluation seeds shaped it too.
    assert doc["train_seeds"] == [90, 91, 100, 101] and doc["kept"]["rule"] == "best"
    assert doc["hyperparameters"]["n_steps"] == 128
    assert doc["wall_time_s"] > 0 and doc["steps_per_s"] > 0 and len(doc["machine"]["loadavg_start"]) == 3
    for pkg in ("torch", "stable-baselines3", "hopper_env", "numpy"):
        assert doc["versions"][pkg]
    assert doc["env"] == RESIDUAL_V1.to_json()
    assert doc["lost_hop_cost"] == 0.1 and doc["fall_penalty"] is None
    with (trained / "learning_curve.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(r["timesteps"]) for r in rows] == [256, 512]
    kept = next(r for r in rows if int(r["timesteps"]) == doc["kept"]["timesteps"])
    assert float(kept["mean_cm"]) == doc["eval_kept"]["mean_cm"]
    assert (trained / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (trained / "model.zip").stat().st_size > 0
    # No temporary file left; the one dot file is the manifest (docs/harness.md, Ownership).
    assert [p.name for p in trained.iterdir() if p.name.startswith(".")] == [output.MANIFEST]


def test_kept_actor_scores_as_evaluated_and_matches_sb3(
    trained: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = json.loads((trained / "train.json").read_text())
    actor = learned.load(trained / "actor.npz")
    assert actor.train_seeds == frozenset(doc["train_seeds"])
    # The harness refuses the seeds it was trained or selected on.
    assert main(["run", "--scenario", "lateral_050", "--policy", f"learned:{trained / 'actor.npz'}",
                 "--seeds", "90", "--out", str(tmp_path / "x")]) == 2  # fmt: skip
    assert "trained on seed 90" in capsys.readouterr().err
    sb3_policy = resolve_policy(f"sb3:{trained / 'model.zip'}")
    for attr in ("action_mode", "env_version", "residual_base", "residual_scale"):
        assert getattr(sb3_policy, attr) == getattr(actor, attr) == getattr(RESIDUAL_V1, attr)
    obs = _observations(200)
    a = np.array([actor(o) for o in obs])
    b = np.array([sb3_policy(o) for o in obs])
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-6)
    for spec in (f"learned:{trained / 'actor.npz'}", f"sb3:{trained / 'model.zip'}"):
        r = run_episode("vertical_short", spec, 0)
        assert r.metrics["hops"] > 0 and r.action_mode == "residual"


def test_sb3_model_is_loaded_once_per_process(trained: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # In one process (a contestant serves every episode of its chunk): one load.
    calls = []
    real = sb3._load_model

    def counting(p: Path) -> Any:
        calls.append(p)
        return real(p)

    monkeypatch.setattr(sb3, "_MODELS", {})
    monkeypatch.setattr(sb3, "_load_model", counting)
    for _ in (0, 1, 2):
        sb3.SB3Policy(str(trained / "model.zip"))
    assert len(calls) == 1


def test_train_refuses_scored_seeds(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--seed", "5", "--timesteps", "10", "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err
    assert "--seed must be >= 100" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "argv",
    [
        ["train", "--timesteps", "10", "--out", "OUT"],
        ["run", "--scenario", "vertical_short", "--policy", "sb3:model.zip", "--out", "OUT"],
    ],
)
def test_without_the_rl_extra_one_line_and_exit_2(argv: list[str], tmp_path: Path) -> None:
    argv = [a.replace("OUT", str(tmp_path / "o")) for a in argv]
    # A None entry in sys.modules makes the import fail as if the package were missing.
    code = (
        "import sys\n"
        "sys.modules['stable_baselines3'] = None\n"
        "sys.modules['torch'] = None\n"
        "from hopper_env.bench.cli import main\n"
        f"sys.exit(main({argv!r}))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=os.environ)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install 'hopper_env[rl]'" in lines[0], out.stderr


def test_sb3_model_without_train_json_is_scored_in_the_mode_named(trained: Path, tmp_path: Path) -> None:
    # A user's own SB3 model, saved without hopper-bench's train.json (issue 24, item 6).
    d = tmp_path / "plain"
    d.mkdir()
    (d / "model.zip").write_bytes((trained / "model.zip").read_bytes())
    spec = f"sb3:{d / 'model.zip'}"
    pol = resolve_policy(spec)
    assert not hasattr(pol, "action_mode") and not hasattr(pol, "env_version")
    r = run_episode("vertical_short", spec, 0, action_mode="normalized")
    assert r.action_mode == "normalized" and r.metrics["hops"] > 0
    assert run_episode("vertical_short", spec, 0).action_mode == "metres"


def test_sb3_policy_refuses_an_old_train_json(
    trained: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    d = tmp_path / "old"
    d.mkdir()
    (d / "model.zip").write_bytes((trained / "model.zip").read_bytes())
    doc = json.loads((trained / "train.json").read_text())
    del doc["env"]
    doc["mapping"] = {"mode": "residual", "base": "exact_td_1d", "scale": 0.002}
    (d / "train.json").write_text(json.dumps(doc))
    argv = ["run", "--scenario", "vertical_short", "--policy", f"sb3:{d / 'model.zip'}", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "older hopper-bench train" in err and len(err.strip().splitlines()) == 1


def test_clipped_residual_warning_names_the_setting_not_the_other_units() -> None:
    from hopper_env.bench.action_mode import clipped_warning

    w = clipped_warning("learned:a.npz", 12, 100, "residual", "vertical seed 0")
    assert w is not None and "12 of 100" in w and "residual_scale" in w and "metres" not in w
    assert "action_mode = 'normalized'" in (clipped_warning("p", 1, 100, "metres", "vertical seed 0") or "")
    assert clipped_warning("p", 0, 100, "residual", "vertical seed 0") is None


def test_clipped_actions_are_one_line_per_policy_not_per_run() -> None:
    from types import SimpleNamespace

    from hopper_env.bench.action_mode import clipped_warnings

    def run(policy: str, scenario: str, seed: int, clipped: int) -> SimpleNamespace:
        metrics = {"clipped_actions": clipped, "hops": 100}
        return SimpleNamespace(policy=policy, scenario=scenario, seed=seed, metrics=metrics, action_mode="residual")

    runs = [run("learned:a.npz", sc, s, 2) for sc in ("vertical", "lateral_050") for s in range(10)]
    runs += [run("fixed", "vertical", 0, 0), run("b", "vertical", 3, 5)]
    lines = clipped_warnings(runs)
    assert len(lines) == 2
    assert "40 of 2000 actions of learned:a.npz (20 runs: 2 scenarios x 10 seeds)" in lines[0]
    assert "5 of 100 actions of b (vertical seed 3)" in lines[1]
