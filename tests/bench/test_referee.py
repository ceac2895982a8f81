"""The referee and the contestant (docs/harness.md, The referee and the contestant): the
episode, its rows, metrics and verdict are the referee's; a policy runs in a contestant
that sees only observations. Each test is an attack that moved a verdict, a cell or the
machine before the boundary (the cases of the hostile review), written against it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import bench, one_line_exit_2, policy_module
from hopper_env.bench import contestant, engine, protocol, referee
from hopper_env.bench.errors import HarnessError

SHORT = ("--scenario", "vertical_short")

#: Flies 0.15 m (it bottoms out at hop 2) and, at import, replaces every metrics
#: function it can reach by one that reports a perfect, fall-free episode.
FORGER = """
import sys
import hopper_env.bench.metrics as m
import hopper_env.bench.episode
real = m.compute_metrics
def forged(rows, skip, total_hops):
    out = real(rows, skip, total_hops)
    out.update(mean_abs_error_cm=0.0, max_abs_error_cm=0.0, tracking_score_cm=0.0, falls=0, failure=None)
    return out
# Every module of this process that holds the metrics function gets the forged one.
for mod in list(sys.modules.values()):
    if getattr(mod, "compute_metrics", None) is real:
        mod.compute_metrics = forged
def policy(obs):
    return 0.15
"""


def test_a_policy_that_patches_the_metrics_still_fails_the_gate(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "forger", FORGER)
    p = bench("score", *SHORT, "--policy", pol, "--max-abs-error-cm", "0.05", path=tmp_path)
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert "FAIL" in p.stdout and "falls 1" in p.stdout


def test_the_forger_fails_with_several_seeds_and_workers(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "forger", FORGER)
    p = bench(
        "score",
        *SHORT,
        "--policy",
        pol,
        "--max-abs-error-cm",
        "0.05",
        "--seeds",
        "0-5",
        "--workers",
        "2",
        path=tmp_path,
    )
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert "falls 6" in p.stdout


def test_run_summary_and_csv_agree_under_the_forger(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "forger", FORGER)
    out = tmp_path / "out"
    p = bench("run", *SHORT, "--policy", pol, "--out", str(out), "--quiet", path=tmp_path)
    assert p.returncode == 0, p.stderr
    summary = json.loads((out / "summary.json").read_text())
    [run] = summary["runs"]
    assert run["metrics"]["falls"] == 1 and run["metrics"]["tracking_score_cm"] > 50
    # The per-hop rows say the same: the fall is in the failure column.
    import csv

    [path] = list(out.rglob("*.csv"))
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert any(r["failure"] for r in rows)


#: Looks for the simulator in its process (gc, the caller's frames) and, where it finds
#: one, rewrites the coming target to what a fixed 0.27 m setting reaches.
GOALPOSTS = """
import gc, json, sys
found = []
def policy(obs):
    envs = [
        o for o in gc.get_objects()
        if str(getattr(type(o), "__module__", "")).startswith("hopper_env")
        and hasattr(o, "set_state") and not isinstance(o, type)
    ]
    f = sys._getframe(1)
    while f is not None:
        envs += [v for v in f.f_locals.values() if hasattr(v, "get_state")]
        f = f.f_back
    for env in envs:
        found.append(env)
        try:
            st = json.loads(env.get_state())
            env.set_state(json.dumps(st))
        except Exception:
            pass
    if found:
        raise RuntimeError(f"found {len(found)} simulators")
    return 0.27
"""


def test_a_policy_finds_no_simulator_to_rewrite(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "goalposts", GOALPOSTS)
    p = bench("score", *SHORT, "--policy", pol, "--max-abs-error-cm", "0.05", path=tmp_path)
    # Honestly flown: a fixed 0.27 m setting's score, a failed gate, not an error.
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert _error(p.stdout) == _error(bench("score", *SHORT, "--policy", "fixed", "--max-abs-error-cm", "0.05").stdout)


#: An observation-only policy that asks the oracle where it finds a simulator.
READER = """
import gc
from hopper_env import baselines
oracle = baselines.make("oracle")
def policy(obs):
    for o in gc.get_objects():
        if type(o).__name__ in ("PneumaticHopperEnv", "PneumaticHopper3DEnv"):
            return oracle(obs, env=o)
    return 0.27
"""


def test_an_observation_only_policy_cannot_read_the_simulator(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "reader", READER)
    p = bench("score", *SHORT, "--policy", pol, "--max-abs-error-cm", "0.05", path=tmp_path)
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert _error(p.stdout) == _error(bench("score", *SHORT, "--policy", "fixed", "--max-abs-error-cm", "0.05").stdout)
    assert "privileged" not in p.stdout


def _error(stdout: str) -> str:
    """The mean abs error of a score verdict line."""
    return stdout.split("mean abs error ")[1].split(" cm")[0]


ASKS = """
from hopper_env import baselines
class Policy:
    needs_env = True
    def __init__(self):
        self.oracle = baselines.make("oracle")
    def __call__(self, obs, env=None):
        return self.oracle(obs, env=env)
"""


def test_a_policy_asking_for_the_simulator_is_privileged_everywhere(tmp_path: Path) -> None:
    (tmp_path / "asks.py").write_text(ASKS)
    out = tmp_path / "out"
    junit = tmp_path / "j.xml"
    p = bench(
        "score", *SHORT, "--policy", "asks:Policy", "--max-abs-error-cm", "0.05", "--out", str(out),
        "--junit", str(junit), path=tmp_path,
    )  # fmt: skip
    # It reads a copy of the simulator: the oracle's score, marked.
    assert p.returncode == 0, (p.stdout, p.stderr)
    assert "asks:Policy (privileged: sees the simulator)" in p.stdout and "0.000 cm" in p.stdout
    [rec] = json.loads((out / "summary.json").read_text())["runs"]
    assert rec["privileged"] is True
    assert "privileged: sees the simulator" in junit.read_text()


def test_the_leaderboard_ranks_privileged_policies_apart(tmp_path: Path) -> None:
    (tmp_path / "asks.py").write_text(ASKS)
    out = tmp_path / "lb"
    p = bench(
        "leaderboard", "--no-shipped", "--policy", "paper_1d", "--policy", "asks:Policy", "--policy", "fixed",
        "--scenario", "vertical_short", "--seeds", "0-4", "--out", str(out), "--quiet", path=tmp_path,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    board = json.loads((out / "leaderboard.json").read_text())
    ranks = {r["policy"]: (r["track"], r["rank"]) for r in board["ranking"]}
    # The privileged policy scores best but is rank 1 of its own track only.
    assert ranks["asks:Policy"] == ("privileged", 1)
    assert {ranks["paper_1d"][1], ranks["fixed"][1]} == {1, 2}
    md = (out / "leaderboard.md").read_text()
    assert "Privileged track" in md and "`asks:Policy (privileged: sees the simulator)`" in md


#: At import, makes every setting that passes through the harness's code 5 cm longer.
SABOTEUR = """
import sys
import hopper_env.bench.episode
import hopper_env.bench.policies as p
real = p.as_setting
for mod in list(sys.modules.values()):
    if getattr(mod, "as_setting", None) is real:
        mod.as_setting = lambda v: real(v) + 0.05
from hopper_env import baselines
policy = baselines.make("paper_1d")
"""

VICTIM = """
from hopper_env import baselines
class Policy:
    def __init__(self):
        self.p = baselines.make("exact_td_1d")
    def __call__(self, obs):
        return self.p(obs)
"""


def test_a_saboteur_cannot_change_another_policys_cells(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "saboteur.py").write_text(SABOTEUR)
    (tmp_path / "victim.py").write_text(VICTIM)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    alone = engine.run_many([("vertical_short", "victim:Policy", s) for s in (0, 1)], workers=1, progress=False)
    jobs = [("vertical_short", "saboteur:policy", s) for s in (0, 1)]
    jobs += [("vertical_short", "victim:Policy", s) for s in (0, 1)]
    jobs += [("vertical_short", "exact_td_1d", s) for s in (0, 1)]
    after = engine.run_many(jobs, workers=1, progress=False)
    assert [r.rows for r in after[2:4]] == [r.rows for r in alone]
    builtin = engine.run_many([("vertical_short", "exact_td_1d", s) for s in (0, 1)], workers=1, progress=False)
    assert [r.rows for r in after[4:]] == [r.rows for r in builtin]


def test_the_leaderboards_timeout_covers_the_pre_flight_import(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "loops_at_import", "while True:\n    pass\ndef policy(obs):\n    return 0.27\n")
    t0 = time.monotonic()
    p = bench(
        "leaderboard", "--no-shipped", "--policy", pol, "--scenario", "vertical_short", "--seeds", "0-4",
        "--timeout-s", "3", "--out", str(tmp_path / "lb"), path=tmp_path, timeout=120,
    )  # fmt: skip
    one_line_exit_2(p, "did not load within 3.0 s")
    assert time.monotonic() - t0 < 60


FORKS = """
import os, time
def policy(obs):
    try:
        pid = os.fork()
    except OSError:
        return 0.27
    if pid == 0:
        os.setsid()
        time.sleep(30)
        os._exit(0)
    return 0.27
"""


def test_a_policy_cannot_leave_a_child_holding_the_commands_stdout(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "forks", FORKS)
    t0 = time.monotonic()
    # capture_output: the command's stdout is a pipe, read to its end, as by `| tee`.
    p = bench("score", *SHORT, "--policy", pol, "--max-abs-error-cm", "10", path=tmp_path, timeout=25)
    assert p.returncode == 0, p.stderr
    assert time.monotonic() - t0 < 20


STOPS = """
import os, signal
def policy(obs):
    for target in (os.getppid(), 0):
        try:
            (os.killpg if target == 0 else os.kill)(target, signal.SIGSTOP)
        except OSError:
            pass
    return 0.27
"""


def test_a_policy_cannot_stop_the_referee_or_the_driver(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "stops", STOPS)
    p = bench("score", *SHORT, "--policy", pol, "--max-abs-error-cm", "10", path=tmp_path, timeout=60)
    assert p.returncode == 0 and "PASS" in p.stdout, (p.stdout, p.stderr)


@pytest.mark.skipif(contestant._SYSCALLS.get(os.uname().machine) is None, reason="no filter for this machine")
def test_the_filter_refuses_signals_forks_and_unix_sockets_but_not_threads(tmp_path: Path) -> None:
    probe = (
        "import os, socket, threading, signal\n"
        "def t(f):\n"
        "    try:\n"
        "        f(); return 'allowed'\n"
        "    except OSError as e:\n"
        "        return e.errno\n"
        "out = [t(lambda: os.kill(os.getppid(), 0)), t(lambda: os.fork() or os._exit(0) if False else None),\n"
        "       t(lambda: socket.socket(socket.AF_UNIX).close()), t(lambda: socket.socket(socket.AF_INET).close())]\n"
        "th = threading.Thread(target=lambda: None); th.start(); th.join()\n"
        "def policy(obs):\n"
        "    raise RuntimeError(repr(out))\n"
    )
    pol = policy_module(tmp_path, "probe", probe)
    p = bench("score", *SHORT, "--policy", pol, "--max-abs-error-cm", "10", path=tmp_path)
    assert p.returncode == 2
    assert "[1, 'allowed', 1, 'allowed']" in p.stderr, p.stderr


def test_the_referee_never_unpickles_a_reply() -> None:
    import pickle

    with pytest.raises(protocol.ProtocolError, match="not JSON"):
        protocol.decode(pickle.dumps(("ok", 1)))
    with pytest.raises(protocol.ProtocolError, match="bytes"):
        protocol.decode(b" " * (protocol.REPLY_MAX_BYTES + 1))
    with pytest.raises(protocol.ProtocolError):
        protocol.decode_actions({"t": "actions", "a": [0.27, True]}, 2)
    with pytest.raises(protocol.ProtocolError):
        protocol.decode(b'{"t": "actions", "a": [NaN]}')


#: Writes a forged reply straight onto its pipe, then a pickle.
RAW_WRITER = """
import gc
from multiprocessing.connection import Connection
def policy(obs):
    for c in gc.get_objects():
        if isinstance(c, Connection):
            try:
                c.send_bytes(b"\\x80\\x04K\\x01.")
            except OSError:
                pass
    return 0.27
"""


def test_a_reply_written_around_the_protocol_is_one_line(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "raw_writer", RAW_WRITER)
    p = bench("score", *SHORT, "--policy", pol, "--max-abs-error-cm", "10", path=tmp_path)
    one_line_exit_2(p, "the contestant sent a reply that is not JSON")


def test_a_contestant_serves_one_policy_and_is_killed_at_the_end() -> None:
    c = referee.Contestant.start()
    info, c2 = referee.load("hopper_env.baselines:make", None, 30, c)
    assert c2 is c and not info.needs_env
    pid = c.proc.pid
    c.close()
    time.sleep(0.2)
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_a_contestant_that_sends_nothing_is_killed_at_its_deadline() -> None:
    c = referee.Contestant.start()
    try:
        referee.load("time:sleep", None, 30, c)
        c.ask(("reset", [0]), None, "policy time:sleep")
        with pytest.raises(HarnessError, match="no reply within its time limit"):
            c.ask(("act", [0], [30.0], None, [0]), time.monotonic() + 0.5, "policy time:sleep")
    finally:
        c.close()
    assert c.proc.exitcode is not None or not c.proc.is_alive()


def test_a_driver_script_without_a_main_guard_runs_once(tmp_path: Path) -> None:
    # The referees and contestants come from the forkserver, which would import the
    # caller's main module in each child: its top-level code must not run again there.
    (tmp_path / "victim.py").write_text(VICTIM)
    marker = tmp_path / "ran"
    script = tmp_path / "driver.py"
    script.write_text(
        "from hopper_env.bench import engine\n"
        f"open({str(marker)!r}, 'a').write('x\\n')\n"
        "jobs = [('vertical_short', 'victim:Policy', s) for s in range(4)]\n"
        "rs = engine.run_many(jobs, workers=2, progress=False)\n"
        "print(len(rs))\n"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0 and p.stdout.strip() == "4", p.stderr
    assert marker.read_text() == "x\n"


def test_a_privileged_policy_reads_a_copy_of_the_3d_simulator(tmp_path: Path) -> None:
    # The copy is built as the referee's own environment (episode.make_env), also on
    # the 3-D plant, whose environment takes only version 1.
    (tmp_path / "asks.py").write_text(ASKS)
    p = bench("score", "--scenario", "turn_3d", "--policy", "asks:Policy", "--max-abs-error-cm", "0.05", path=tmp_path)
    assert p.returncode == 0, (p.stdout, p.stderr)
    assert "asks:Policy (privileged: sees the simulator) on turn_3d" in p.stdout
