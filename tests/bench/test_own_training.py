"""The recipes for your own training code run as documented (docs/harness.md, Your own
training code; examples/own_training/), on tiny budgets: what they learn is measured
by the scripts themselves into results/learned/own_training.md, not here."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from conftest import bench
from hopper_env import learned

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "own_training"


def script(name: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, timeout=300, cwd=cwd
    )


def test_the_gymnasium_loop_writes_a_policy_the_harness_scores(tmp_path: Path) -> None:
    p = script("linear_cem.py", "--iterations", "2", "--population", "4", "--eval-seeds", "1", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "tracking score" in p.stdout and "random_targets seeds 0-0" in p.stdout
    doc = json.loads((tmp_path / "linear_policy.json").read_text())
    assert len(doc["w"]) == len(doc["mean"]) == len(doc["var"])
    # As a user scores it: the module on PYTHONPATH, the weights found by name.
    out = bench("score", "--scenario", "vertical_short", "--policy", "linear_cem:policy", "--max-abs-error-cm", "100",
                path=EXAMPLES, cwd=tmp_path)  # fmt: skip
    assert out.returncode in (0, 1) and ("PASS" in out.stdout or "FAIL" in out.stdout), out.stderr
    # Its training seeds are refused when scoring, as for any tuned or learned policy.
    refused = bench("score", "--scenario", "vertical_short", "--policy", "linear_cem:policy", "--seeds", "100",
                    "--max-abs-error-cm", "100", path=EXAMPLES, cwd=tmp_path)  # fmt: skip
    assert refused.returncode == 2 and "tuned or trained on seed 100" in refused.stderr


def test_the_sb3_recipe_exports_an_actor_in_its_mode(tmp_path: Path) -> None:
    p = script("sb3_ppo.py", "--timesteps", "512", "--eval-seeds", "1", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    actor = learned.load(tmp_path / "ppo_actor.npz")
    assert actor.action_mode == "normalized" and actor.env_version == 1
    assert actor.train_seeds == frozenset(range(100, 108))
    assert os.path.getsize(tmp_path / "ppo_actor.npz") > 0
