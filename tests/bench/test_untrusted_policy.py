"""A controller is untrusted code and the verdict is the parent's (issue 22, What to
build 1 and 6): every policy runs in a worker process, and any way that worker ends
without a result is one line and exit 2 (docs/harness.md, The referee and the contestant)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from test_harness_reliability import SCORE

from conftest import bench, one_line_exit_2, policy_module
from hopper_env.bench import engine, engine_ray, worker
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.referee import run_episode

# Case 1: SystemExit outside the policy call.

OUTSIDE_THE_CALL = {
    "float": "class V(float):\n    def __float__(self):\n        raise SystemExit(0)\n"
    "def policy(obs):\n    return V(0.27)\n",
    "reset": "class P:\n    @property\n    def reset(self):\n        raise SystemExit(0)\n"
    "    def __call__(self, obs):\n        return 0.27\npolicy = P()\n",
    "action_mode": "class P:\n    @property\n    def action_mode(self):\n        raise SystemExit(0)\n"
    "    def __call__(self, obs):\n        return 0.27\npolicy = P()\n",
    "needs_env": "class P:\n    @property\n    def needs_env(self):\n        raise SystemExit(0)\n"
    "    def __call__(self, obs):\n        return 0.27\npolicy = P()\n",
    "reshape": "import numpy as np\nclass A(np.ndarray):\n"
    "    def reshape(self, *a, **k):\n        raise SystemExit(0)\n"
    "def policy(obs):\n    return np.array([0.27]).view(A)\n",
}


@pytest.mark.parametrize("where", sorted(OUTSIDE_THE_CALL))
def test_system_exit_outside_the_policy_call_is_exit_2(tmp_path: Path, where: str) -> None:
    pol = policy_module(tmp_path, f"exits_in_{where}", OUTSIDE_THE_CALL[where])
    one_line_exit_2(bench(*SCORE, "--policy", pol, path=tmp_path), "SystemExit")


# Case 2: os._exit in a policy, with one seed and one worker too.


@pytest.mark.parametrize("when", ["import", "call"])
def test_os_exit_0_with_one_seed_and_one_worker_is_exit_2(tmp_path: Path, when: str) -> None:
    body = (
        "import os\nos._exit(0)\ndef policy(obs):\n    return 0.27\n"
        if when == "import"
        else "import os\ndef policy(obs):\n    os._exit(0)\n"
    )
    pol = policy_module(tmp_path, f"os_exit_at_{when}", body)
    p = bench(*SCORE, "--policy", pol, "--workers", "1", path=tmp_path)
    one_line_exit_2(p, "process died without a result (exit code 0)")
    assert f"policy {pol}" in p.stderr


# Case 3: the timeout is the parent's; a thread left running does not hold the command.


@pytest.mark.parametrize("defeat", ["signal.signal(signal.SIGALRM, signal.SIG_IGN)", "signal.alarm(0)"])
def test_a_policy_cannot_switch_off_the_timeout(tmp_path: Path, defeat: str) -> None:
    body = f"import signal\ndef policy(obs):\n    {defeat}\n    while True:\n        pass\n"
    pol = policy_module(tmp_path, "no_alarm", body)
    p = bench(*SCORE, "--policy", pol, "--timeout-s", "1", path=tmp_path, timeout=30)
    one_line_exit_2(p, f"policy {pol} on vertical_short seed 0 did not finish the episode within 1.0 s")


def test_a_non_daemon_thread_left_running_does_not_hang_the_command(tmp_path: Path) -> None:
    body = (
        "import threading, time\nfrom hopper_env import baselines\n"
        "threading.Thread(target=time.sleep, args=(3600,)).start()\n"
        "policy = baselines.make('paper_1d')\n"
    )
    pol = policy_module(tmp_path, "leaves_a_thread", body)
    p = bench(*SCORE, "--policy", pol, "--seeds", "0-1", path=tmp_path, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith(f"PASS: {pol} on vertical_short seeds 0,1")


# Case 15: a policy's os.chdir and prints move no output and no verdict line.


def test_chdir_and_prints_in_a_policy_move_no_output(tmp_path: Path) -> None:
    (tmp_path / "elsewhere").mkdir()
    body = (
        "import os\nfrom hopper_env import baselines\nos.chdir('elsewhere')\nprint('noise at import')\n"
        "_p = baselines.make('paper_1d')\n"
        "def policy(obs):\n    print('noise at a hop')\n    return _p(obs)\n"
    )
    pol = policy_module(tmp_path, "wanders", body)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    argv = [*SCORE, "--policy", pol, "--out", "out", "--junit", "gate.xml"]
    p = subprocess.run(
        [sys.executable, "-m", "hopper_env.bench.cli", *argv],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env=env,
    )
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "out" / "summary.json").is_file() and (tmp_path / "gate.xml").is_file()
    assert list((tmp_path / "elsewhere").iterdir()) == []
    assert p.stdout.splitlines() == [ln for ln in p.stdout.splitlines() if ln.startswith("PASS: ")]
    assert "noise at import" in p.stderr and "noise at a hop" in p.stderr


# Case 4: killing the driver leaves no worker alive.


def _alive(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "\nState:\tZ" not in status  # a zombie has ended; only its parent's reaping is left


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_killing_the_driver_kills_its_workers(tmp_path: Path, sig: signal.Signals) -> None:
    pids = tmp_path / "pids"
    pids.mkdir()
    body = f"import os\ndef policy(obs):\n    open(os.path.join({str(pids)!r}, str(os.getpid())), 'w').close()\n"
    body += "    while True:\n        pass\n"
    pol = policy_module(tmp_path, "spins", body)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    argv = [*SCORE, "--policy", pol, "--seeds", "0-1", "--workers", "2"]
    driver = subprocess.Popen(
        [sys.executable, "-m", "hopper_env.bench.cli", *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )
    try:
        for _ in range(600):  # until both workers are in their episode (at most 60 s)
            if len(list(pids.iterdir())) == 2:
                break
            time.sleep(0.1)
        workers = [int(q.name) for q in pids.iterdir()]
        assert len(workers) == 2
        driver.send_signal(sig)
        driver.wait(30)
        for _ in range(100):  # until every worker has ended (at most 10 s)
            if not any(_alive(w) for w in workers):
                break
            time.sleep(0.1)
        assert not any(_alive(w) for w in workers)
    finally:
        driver.kill()
        driver.wait()


# Case 5: Ray fails fast on an unreachable address, and SIGTERM ends it promptly.


def test_an_unreachable_ray_address_is_one_line_and_exit_2(tmp_path: Path) -> None:
    argv = ("run", "--scenario", "vertical_short", "--policy", "fixed", "--quiet", "--out", str(tmp_path / "o"))
    p = bench(*argv, "--engine", "ray", "--address", "127.0.0.1:1", timeout=60)
    one_line_exit_2(p, "cannot reach Ray at 127.0.0.1:1")
    assert not (tmp_path / "o").exists()


def test_the_reach_check_is_bounded_and_leaves_other_addresses_to_ray() -> None:
    assert engine_ray.CONNECT_TIMEOUT_S <= 5
    with pytest.raises(HarnessError, match="cannot reach Ray at ray://127.0.0.1:1"):
        engine_ray.check_reachable("ray://127.0.0.1:1")
    engine_ray.check_reachable("auto")  # no HOST:PORT: Ray's to resolve


def test_sigterm_while_ray_runs_is_an_interrupt() -> None:
    before = signal.getsignal(signal.SIGTERM)  # Ray's own, once an earlier test ran ray.init
    with pytest.raises(KeyboardInterrupt), engine_ray._sigterm_interrupts():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler interrupts this sleep; the test does not wait it out
    assert signal.getsignal(signal.SIGTERM) is before


# The worker's results are the driver's bits, forked or from the forkserver.


def test_results_from_a_worker_are_the_episode_bits_fork_and_forkserver() -> None:
    job = ("vertical_short", "paper_1d", 3)
    here = run_episode(*job)
    ((_, forked),) = engine.iter_results([job], 1)
    assert worker._context().get_start_method() == "fork"
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()  # a driver with a thread of its own forks unsafely: forkserver then
    try:
        assert worker._context().get_start_method() == "forkserver"
        ((_, served),) = engine.iter_results([job], 1)
    finally:
        stop.set()
        t.join()
    assert forked.rows == here.rows == served.rows and forked.metrics == here.metrics == served.metrics
