"""End a local sweep's Ray processes when its driver dies, however it dies.

A local sweep starts Ray from the driver (the GCS, the raylet, the monitors and, under the raylet, the
dashboard and runtime-env agents). A driver killed alone (``kill -9 <pid>``) leaves the two agents running,
re-parented to init. :func:`start_reaper` starts a small watcher in a session of its own that keeps a list of
the driver's descendants (each with its start time, so that a reused process id is never touched) and, once
the driver is gone, kills those still running. After a normal end (``ray.shutdown``) nothing is left to kill.

The watcher is ``python -m experiments.ray_reaper DRIVER_PID [--interval S]``; it needs ``psutil`` (a
dependency of the package).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import psutil

#: Seconds between two looks at the driver's descendants.
INTERVAL_S = 1.0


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
        [sys.executable, "-m", "experiments.ray_reaper", str(driver), "--interval", str(interval_s)],
        start_new_session=True,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return _STARTED[driver]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m experiments.ray_reaper", description=__doc__.split("\n\n")[0])
    parser.add_argument("driver", type=int, help="process id of the sweep's driver")
    parser.add_argument("--interval", type=float, default=INTERVAL_S, help="seconds between two looks")
    args = parser.parse_args(argv)
    if args.interval <= 0:
        parser.error(f"--interval must be > 0, got {args.interval}")
    watch(args.driver, args.interval)


if __name__ == "__main__":
    main()
