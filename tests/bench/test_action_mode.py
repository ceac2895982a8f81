"""The harness knows a policy's action mode and counts clipped actions
(docs/harness.md, Action mode and clipped actions)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hopper_env.bench.cli import main
from hopper_env.bench.referee import run_episode
from hopper_env.bench.reports import metrics_table

CTRL = '''
class Normalized:
    """Returns a normalized setting; declares it."""
    action_mode = "normalized"
    def __call__(self, obs):
        return 0.8

class NormalizedV1:
    """The same value in the normalized mode of environment version 1."""
    action_mode = "normalized"
    env_version = 1
    def __call__(self, obs):
        return 0.8

class Undeclared:
    """The same value, without saying it is normalized."""
    def __call__(self, obs):
        return 0.8

class BadMode:
    action_mode = "inches"
    def __call__(self, obs):
        return 0.8

def metres(obs):
    return 0.27

class ResidualZero:
    """No correction to the default base, exact_td_1d."""
    action_mode = "residual"
    def __call__(self, obs):
        return 0.0

class ResidualFixed:
    action_mode = "residual"
    residual_base = "fixed"
    residual_scale = 0.004
    def __call__(self, obs):
        return -0.5

class ResidualOracle:
    action_mode = "residual"
    residual_base = "oracle"
    def __call__(self, obs):
        return 0.0

class MetresWithBase:
    residual_base = "fixed"
    def __call__(self, obs):
        return 0.27
'''


@pytest.fixture
def ctrl(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    (tmp_path / "am_ctrl.py").write_text(CTRL)
    monkeypatch.syspath_prepend(str(tmp_path))
    return "am_ctrl"


def test_declared_normalized_policy_runs_in_normalized_mode(ctrl: str) -> None:
    res = run_episode("vertical_short", f"{ctrl}:Normalized", 0)
    assert res.action_mode == "normalized"
    assert res.metrics["clipped_actions"] == 0
    # 0.8 on [-1, 1] maps linearly onto [0.15, 0.285] m.
    assert [r["action_applied"] for r in res.rows] == pytest.approx([0.15 + (0.8 + 1) / 2 * 0.135] * len(res.rows))


def test_the_3d_plant_refuses_a_mode_of_version_0(ctrl: str, capsys: pytest.CaptureFixture[str]) -> None:
    # v0 maps a normalized action onto the whole box, v1 piecewise onto [0.192, 0.285] m; the
    # 3-D environment has v1 only, so an undeclared version (read as 0) is refused.
    args = ["--scenario", "vertical_3d", "--max-abs-error-cm", "100"]
    assert main(["score", *args, "--policy", f"{ctrl}:Normalized"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "normalized mode of env_version 0" in err[0], err
    res = run_episode("vertical_3d", f"{ctrl}:NormalizedV1", 0)
    assert res.action_mode == "normalized"
    v1 = 0.282 + 0.003 * 0.8  # docs/environment.md, Action space
    assert [r["action_applied"] for r in res.rows] == pytest.approx([v1] * len(res.rows))
    # In metres the versions differ only in the reward, which is not scored.
    assert run_episode("vertical_3d", f"{ctrl}:metres", 0).metrics["hops"] > 0


def test_flag_gives_the_mode_of_an_undeclared_policy(ctrl: str) -> None:
    flagged = run_episode("vertical_short", f"{ctrl}:Undeclared", 0, action_mode="normalized")
    declared = run_episode("vertical_short", f"{ctrl}:Normalized", 0)
    assert flagged.action_mode == "normalized"
    assert flagged.rows == declared.rows


def test_undeclared_normalized_policy_is_caught_by_the_clipped_count(
    ctrl: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", "--scenario", "vertical_short", "--policy", f"{ctrl}:Undeclared", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    run = json.loads((out / "summary.json").read_text())["runs"][0]
    assert run["action_mode"] == "metres"
    # 0.8 m is above the 0.285 m bound: every hop is clipped, and said so.
    assert run["metrics"]["clipped_actions"] == run["metrics"]["hops"] == 20
    assert "clipped 20" in cap.out
    assert "20 of 20 actions" in cap.err and "--action-mode normalized" in cap.err
    table = (out / "table.md").read_text()
    assert "clipped actions" in table.splitlines()[0]
    assert table.splitlines()[2].split("|")[-3].strip() == "20"


def test_a_policy_in_its_mode_has_no_clipped_actions(ctrl: str) -> None:
    assert run_episode("vertical_short", f"{ctrl}:metres", 0).metrics["clipped_actions"] == 0


def test_clipped_actions_counts_exactly_the_clipped_hops(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Alternating in-range and out-of-range settings: half the hops clipped.
    (tmp_path / "alt_ctrl.py").write_text(
        "class Alt:\n"
        "    def reset(self):\n        self.k = 0\n"
        "    def __call__(self, obs):\n        self.k += 1\n        return 0.30 if self.k % 2 else 0.27\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    res = run_episode("vertical_short", "alt_ctrl:Alt", 0)
    clipped = [r["action_applied"] != r["action"] for r in res.rows]
    assert res.metrics["clipped_actions"] == sum(clipped) == (len(res.rows) + 1) // 2


def test_table_has_the_tracking_score_next_to_the_raw_metrics(ctrl: str) -> None:
    res = run_episode("vertical_short", f"{ctrl}:metres", 0)
    table = metrics_table([res])
    head = [c.strip() for c in table.splitlines()[0].split("|")]
    row = [c.strip() for c in table.splitlines()[2].split("|")]
    assert head.index("tracking score (cm)") < head.index("mean abs (cm)")
    assert row[head.index("tracking score (cm)")] == f"{res.metrics['tracking_score_cm']:.3f}"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--policy", "am_ctrl:BadMode"], "declares action_mode 'inches'; allowed: 'metres', 'normalized'"),
        (["--policy", "am_ctrl:Normalized", "--action-mode", "metres"], "declares action_mode 'normalized' but"),
        (["--policy", "paper_1d", "--action-mode", "inches"], "invalid choice: 'inches'"),
    ],
)
def test_bad_action_modes_are_one_line_errors(
    ctrl: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    try:
        code = main(["score", "--scenario", "vertical_short", "--max-abs-error-cm", "5", *args])
    except SystemExit as e:  # argparse's own errors
        code = int(e.code or 0)
    assert code == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1


def test_a_residual_policy_is_scored_on_its_base_plus_correction(ctrl: str) -> None:
    zero = run_episode("lateral_050", f"{ctrl}:ResidualZero", 0)
    base = run_episode("lateral_050", "exact_td_1d", 0)
    assert zero.action_mode == "residual" and zero.metrics["clipped_actions"] == 0
    assert [r["apex_height"] for r in zero.rows] == [r["apex_height"] for r in base.rows]
    fixed = run_episode("vertical_short", f"{ctrl}:ResidualFixed", 0)
    assert [r["action_applied"] for r in fixed.rows] == pytest.approx([0.27 - 0.5 * 0.004] * len(fixed.rows))


@pytest.mark.parametrize(
    ("policy", "needle"),
    [
        ("am_ctrl:ResidualOracle", "residual_base 'oracle' is not allowed"),
        ("am_ctrl:MetresWithBase", "declares residual_base but its action mode is metres"),
    ],
)
def test_bad_residual_policies_are_one_line_errors(
    ctrl: str, capsys: pytest.CaptureFixture[str], policy: str, needle: str
) -> None:
    code = main(["score", "--scenario", "vertical_short", "--max-abs-error-cm", "5", "--policy", policy])
    assert code == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
