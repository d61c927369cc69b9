"""End a local sweep's Ray processes when its driver dies, however it dies.

A local sweep starts Ray from the driver (the GCS, the raylet, the monitors and, under the raylet, the
dashboard and runtime-env agents). A driver killed alone (``kill -9 <pid>``) leaves the two agents running,
re-parented to init. :func:`start_reaper` starts a small watcher in a session of its own that keeps a list of
the driver's descendants (each with its start time, so that a reused process id is never touched) and, once
the driver is gone, kills those still running. After a normal end (``ray.shutdown``) nothing is left to kill.

The watcher is a Python process that runs :func:`watch` (:data:`WATCHER`, not a command of its own); it
needs ``psutil`` (a dependency of the package).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import psutil

#: Seconds between two looks at the driver's descendants.
INTERVAL_S = 1.0
#: The watcher's program (``python -c WATCHER DRIVER_PID INTERVAL_S``).
WATCHER = "import sys; from experiments.ray_reaper import watch; watch(int(sys.argv[1]), float(sys.argv[2]))"


def descendants(pid: int) -> dict[int, float]:
    """Process id -> start time (s since the epoch) of every living descendant of ``pid`` ({} if it is gone)."""
    try:
        children = psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return {}
    found = {}
    for child in children:
        try:
            found[child.pid] = child.create_time()
        except psutil.NoSuchProcess:
            continue
    return found


def kill_remaining(processes: dict[int, float]) -> list[int]:
    """SIGKILL each process of ``processes`` (id -> start time) that still runs with the same start time.

    :return: the ids that were killed.
    """
    killed = []
    for pid, started in processes.items():
        try:
            process = psutil.Process(pid)
            if process.create_time() != started:
                continue
            process.kill()
            killed.append(pid)
        except psutil.NoSuchProcess:
            continue
    return killed


def watch(driver: int, interval_s: float = INTERVAL_S) -> list[int]:
    """Follow ``driver``'s descendants until it exits, then kill the ones that outlived it.

    :param driver: process id of the sweep's driver.
    :param interval_s: seconds between two looks (> 0).
    :return: the ids that were killed.
    """
    if interval_s <= 0:
        raise ValueError(f"interval_s must be > 0, got {interval_s}")
    known: dict[int, float] = {}
    while psutil.pid_exists(driver):
        try:
            if psutil.Process(driver).status() == psutil.STATUS_ZOMBIE:
                break
        except psutil.NoSuchProcess:
            break
        known.update(descendants(driver))
        time.sleep(interval_s)
    known.pop(os.getpid(), None)  # the watcher is a child of the driver too
    return kill_remaining(known)


#: The watchers started by this process, by driver id (one per driver).
_STARTED: dict[int, subprocess.Popen[bytes]] = {}


def start_reaper(driver: int, interval_s: float = INTERVAL_S) -> subprocess.Popen[bytes]:
    """Start the watcher of :func:`watch` for ``driver`` in a session of its own, so that a signal to the
    driver's process group does not reach it; it exits by itself after the driver. A driver that already has
    a running watcher from this process keeps it."""
    running = _STARTED.get(driver)
    if running is not None and running.poll() is None:
        return running
    _STARTED[driver] = subprocess.Popen(
        [sys.executable, "-c", WATCHER, str(driver), str(interval_s)],
        start_new_session=True,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return _STARTED[driver]
