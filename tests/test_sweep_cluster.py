"""``slow``: the sweep on a real two-node Ray cluster, one node killed mid-trial.

A Ray head and a second Ray node are started as separate ``ray start`` processes on this machine, each with
its own ports and temp folder and one CPU, as two machines would be; the sweep joins them with
``--address``. Once a trial running on the second node has checkpointed, every process of that node is
SIGKILLed (its process group, raylet and agents, and the workers they started). The trial must restart
from its checkpoint on the head and both trials must end with the result files of uninterrupted runs. Every
process started here is killed at the end, by node (never ``ray stop``, which would stop other Ray
instances too).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from result_fixtures import as_stored

from experiments.result_files import read_result
from experiments.sweep_specs import EXPERIMENTS, QUICK_PARAMS, QUICK_SCENARIO
from experiments.trial import run_trial

ROOT = Path(__file__).resolve().parent.parent
RAY = str(Path(sys.executable).with_name("ray"))
UNSTABLE = ("train_seconds", "total_seconds", "checkpoint_every", "resumed_at", "series_file")
SWEEP = ["convergence", "--quick", "--algos", "hmcd", "--seeds", "0", "1", "--timesteps", "400"]
SWEEP += ["--checkpoint-every", "100", "--eval-every", "200", "--eval-episodes", "2", "--max-failures", "2"]


def free_base(span: int = 100) -> int:
    """A port with ``span`` free ports above it (checked by binding each)."""
    for _ in range(50):
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            base = int(probe.getsockname()[1]) // 100 * 100
        if base + span >= 65535:
            continue
        try:
            for port in range(base, base + span):
                with socket.socket() as test:
                    test.bind(("127.0.0.1", port))
            return base
        except OSError:
            continue
    raise RuntimeError("no free port range")


def node_flags(base: int) -> list[str]:
    """The ports of one node, all in ``[base, base + 40)``."""
    return [
        *("--node-manager-port", str(base + 1), "--object-manager-port", str(base + 2)),
        *("--dashboard-agent-listen-port", str(base + 3), "--dashboard-agent-grpc-port", str(base + 4)),
        *("--metrics-export-port", str(base + 5), "--runtime-env-agent-port", str(base + 6)),
        *("--min-worker-port", str(base + 10), "--max-worker-port", str(base + 39)),
        *("--num-cpus", "1", "--disable-usage-stats"),
    ]


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[dict[str, Any]]:
    """A head (``head``) and a second node (``node``): their process groups and the address."""
    base = free_base()
    address = f"127.0.0.1:{base}"
    groups: dict[str, int] = {}
    # short temp folders: Ray's socket paths must stay under the 107-character limit
    temp = Path(f"/tmp/rc{base}")
    head = [RAY, "start", "--head", "--port", str(base), "--include-dashboard", "false"]
    head += ["--ray-client-server-port", str(base + 7), "--dashboard-port", str(base + 8)]
    node = [RAY, "start", "--address", address]
    env = dict(os.environ, RAY_ADDRESS="")
    try:
        for name, command, offset in (("head", head, 10), ("node", node, 50)):
            folder = temp / name
            folder.mkdir(parents=True)
            args = [*command, "--temp-dir", str(folder), *node_flags(base + offset)]
            # a session of its own: the node's daemons form one process group, which is how it is killed
            subprocess.run(args, check=True, capture_output=True, env=env, timeout=120, start_new_session=True)
            groups[name] = session_group(folder)
            assert groups[name] != os.getpgrp()
        yield {"address": address, "groups": groups}
    finally:
        for group in groups.values():
            kill_node(group)
        subprocess.run(["rm", "-rf", str(temp)], check=False)


def session_group(folder: Path) -> int:
    """The process group of the raylet whose session lives under ``folder`` (``ray start`` detaches it)."""
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            with contextlib.suppress(OSError):
                words = (entry / "cmdline").read_bytes().split(b"\0")
                if words[0].endswith(b"/raylet") and any(str(folder).encode() in w for w in words):
                    return os.getpgid(int(entry.name))
        time.sleep(0.2)
    raise AssertionError(f"no raylet for {folder}")


def node_processes(group: int) -> set[int]:
    """The processes of one node: its process group and everything they started (Ray's workers get a
    process group of their own)."""
    parents: dict[int, int] = {}
    members = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            with contextlib.suppress(OSError, ValueError, IndexError):
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
                pid, parent, pgid = int(entry.name), int(fields[1]), int(fields[2])
                parents[pid] = parent
                if pgid == group:
                    members.add(pid)
    grown = True
    while grown:
        children = {pid for pid, parent in parents.items() if parent in members} - members
        members |= children
        grown = bool(children)
    return members


def kill_node(group: int) -> None:
    for pid in node_processes(group):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


def reports(storage: Path) -> list[dict[str, Any]]:
    found = []
    for path in storage.glob("*/hmcd_seed*_*/result.json"):
        found += [json.loads(line) | {"trial": path.parent.name} for line in path.read_text().splitlines() if line]
    return found


def stable(result: dict[str, Any]) -> str:
    """The result's fields that must not depend on the run, its series at their stored precision."""
    return json.dumps({k: v for k, v in as_stored(result).items() if k not in UNSTABLE}, sort_keys=True)


@pytest.mark.slow
def test_a_sweep_survives_losing_a_node_mid_trial(tmp_path: Path, cluster: dict[str, Any]) -> None:
    specs = EXPERIMENTS["convergence"].specs(
        [0, 1], 400, algos=["hmcd"], env_kwargs=QUICK_SCENARIO, params=QUICK_PARAMS, eval_episodes=2, eval_every=200
    )
    storage, results = tmp_path / "tune", tmp_path / "results"
    env = dict(os.environ, SB3_HMCD_SWEEP_KEY=str(tmp_path / "key"), WANDB_MODE="offline")
    where = ["--address", cluster["address"], "--storage", str(storage), "--results", str(results)]
    driver = subprocess.Popen(
        [sys.executable, "-m", "experiments", "sweep", *SWEEP, *where],
        cwd=ROOT,
        env=env,
        stdout=open(tmp_path / "log", "wb"),  # noqa: SIM115
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    try:
        node = cluster["groups"]["node"]

        def on_node() -> list[dict[str, Any]]:
            pids = node_processes(node)
            return [r for r in reports(storage) if r["timesteps"] >= 100 and "finished" not in r and r["pid"] in pids]

        deadline = time.monotonic() + 240
        while not (checkpointed := on_node()):
            assert time.monotonic() < deadline and driver.poll() is None, (tmp_path / "log").read_text()[-3000:]
            time.sleep(0.1)
        kill_node(node)  # the second node, all of it: raylet, agents, its workers
        assert driver.wait(timeout=400) == 0, (tmp_path / "log").read_text()[-3000:]
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(driver.pid, signal.SIGKILL)
    killed = checkpointed[0]["trial"].split("_")[0] + "_" + checkpointed[0]["trial"].split("_")[1]
    log = (tmp_path / "log").read_text()
    assert f"{killed}: failed (1 so far), restarting from its checkpoint" in log
    for spec in specs:
        found = read_result(results / "convergence" / "hmcd" / f"seed_{spec.seed}" / "result.json")
        assert stable(found) == stable(run_trial(spec)), f"{spec.run_name} differs from an uninterrupted run"
        if spec.run_name == killed:
            assert found["resumed_at"] and found["resumed_at"][0] >= 100
