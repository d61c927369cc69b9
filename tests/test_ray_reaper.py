"""The sweep's Ray reaper: processes that outlive a SIGKILLed driver are ended (issue 33, item 5)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil
import pytest

from experiments import ray_reaper

ROOT = Path(__file__).resolve().parent.parent


def _wait_gone(pids: list[int], timeout_s: float = 20.0) -> list[int]:
    deadline = time.monotonic() + timeout_s
    alive = pids
    while alive and time.monotonic() < deadline:
        alive = [p for p in pids if psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
        time.sleep(0.2)
    return alive


def _cmdline(pid: int) -> list[str]:
    try:
        return psutil.Process(pid).cmdline()
    except psutil.Error:
        return []


def test_a_grandchild_that_outlives_its_killed_driver_is_killed(tmp_path: Path) -> None:
    """A 'driver' starts a child that starts a long-sleeping grandchild (as the raylet starts Ray's agents);
    the driver is SIGKILLed, the child exits, the grandchild is re-parented and would run on: the reaper ends
    it, and only it."""
    pid_file = tmp_path / "grandchild"
    driver = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent(
                f"""
                import subprocess, sys, time
                child = subprocess.Popen([sys.executable, "-c", "import subprocess, sys; "
                    "p = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(120)']); "
                    "open({str(pid_file)!r}, 'w').write(str(p.pid)); import time; time.sleep(120)"])
                time.sleep(120)
                """
            ),
        ]
    )
    bystander = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        reaper = ray_reaper.start_reaper(driver.pid, interval_s=0.1)
        deadline = time.monotonic() + 20
        while not (pid_file.exists() and pid_file.read_text()) and time.monotonic() < deadline:
            time.sleep(0.1)
        grandchild = int(pid_file.read_text())
        time.sleep(0.5)  # the reaper has seen the grandchild
        driver.send_signal(signal.SIGKILL)
        driver.wait()
        assert _wait_gone([grandchild]) == []
        assert reaper.wait(timeout=20) == 0
        assert bystander.poll() is None
    finally:
        for process in (driver, bystander):
            process.kill()


def test_start_time_guards_reused_ids() -> None:
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        started = psutil.Process(sleeper.pid).create_time()
        assert ray_reaper.kill_remaining({sleeper.pid: started - 100.0}) == []
        assert sleeper.poll() is None
        assert ray_reaper.kill_remaining({sleeper.pid: started}) == [sleeper.pid]
        assert sleeper.wait(timeout=10) == -signal.SIGKILL
    finally:
        sleeper.kill()


def test_one_watcher_per_driver_and_bad_interval() -> None:
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        first = ray_reaper.start_reaper(sleeper.pid, interval_s=0.1)
        assert ray_reaper.start_reaper(sleeper.pid, interval_s=0.1) is first
    finally:
        sleeper.kill()
        sleeper.wait()
    assert first.wait(timeout=20) == 0
    with pytest.raises(ValueError, match="interval_s must be > 0"):
        ray_reaper.watch(os.getpid(), interval_s=0.0)


@pytest.mark.slow
def test_ray_agents_end_with_a_sigkilled_sweep_driver(tmp_path: Path) -> None:
    """A driver that starts local Ray the way the sweep does (``init_ray``) is SIGKILLed: within seconds no
    process of its Ray instance is left (without the reaper the dashboard and runtime-env agents stay)."""
    script = (
        "import os, time; from experiments.sweep import init_ray; init_ray(None, 1); "
        "print(os.getpid(), flush=True); time.sleep(300)"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "envs")])}
    driver = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    try:
        assert driver.stdout is not None
        assert int(driver.stdout.readline()) == driver.pid
        deadline, titles = time.monotonic() + 60, ""
        while time.monotonic() < deadline and not ("DashboardAgent" in titles and "RuntimeEnvAgent" in titles):
            ray_processes = ray_reaper.descendants(driver.pid)
            titles = " ".join(" ".join(_cmdline(p)) for p in ray_processes)
            time.sleep(0.5)
        assert "DashboardAgent" in titles and "RuntimeEnvAgent" in titles, titles
        time.sleep(1.5)  # the reaper has seen them all
        driver.send_signal(signal.SIGKILL)
        driver.wait()
        assert _wait_gone(list(ray_processes), timeout_s=30) == []
    finally:
        driver.kill()
