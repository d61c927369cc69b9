"""The learner side of the suite: gradient-step cost against SAC, FLOPs, matmul throughput, memory.

The gradient-step timing reuses ``benchmarks/bench_learner.py`` (``build`` and ``time_steps``); if
that module only offers a printing ``main()``, its output is captured instead, and if it or the
algorithms of ``sb3_hmcd`` are missing the sections are skipped with the reason.
"""

from __future__ import annotations

import contextlib
import io
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path
from types import ModuleType
from typing import Any

ALGORITHMS = ("HMCD", "MASAC", "MADDPG", "SAL")


def bench_learner_module() -> tuple[ModuleType | None, str]:
    """``benchmarks.bench_learner``, or ``None`` and why it cannot be used."""
    try:
        from . import bench_learner
    except Exception as error:  # ImportError while sb3_hmcd lacks the algorithms, or a broken module
        return None, f"benchmarks/bench_learner.py could not be imported ({type(error).__name__}: {error})"
    if callable(getattr(bench_learner, "build", None)) and callable(getattr(bench_learner, "time_steps", None)):
        return bench_learner, ""
    if callable(getattr(bench_learner, "main", None)):
        return bench_learner, "main-only"
    return None, "benchmarks/bench_learner.py has neither build()/time_steps() nor main()"


def set_threads(threads: int) -> int:
    """``torch.set_num_threads`` (0 leaves it) and the count in use."""
    import torch

    if threads > 0:
        torch.set_num_threads(threads)
    return torch.get_num_threads()


def _interleaved(
    module: ModuleType, names: list[str], n_agents: int, hidden: int, batch: int, steps: int, rounds: int, warmup: int
) -> tuple[dict[str, Any], dict[str, Any]]:
    """ms per gradient step of each learner, interleaved round by round; ratios to SAC per round."""
    models, errors = {}, {}
    for name in names:
        try:
            models[name] = module.build(name, n_agents, hidden, batch, "cpu", fill=4 * batch)
            module.time_steps(models[name], warmup, "cpu")
        except Exception as error:  # an unfinished algorithm must not sink the whole suite
            errors[name] = f"{type(error).__name__}: {error}"
    times: dict[str, list[float]] = {name: [] for name in models}
    order = list(models)
    for index in range(rounds):
        for name in order[index % len(order) :] + order[: index % len(order)]:
            times[name].append(float(module.time_steps(models[name], steps, "cpu")))
    result: dict[str, Any] = {}
    for name, values in times.items():
        entry: dict[str, Any] = {"ms_per_step": statistics.median(values), "repeats_ms": values}
        if "SAC" in times:
            entry["x_sac"] = statistics.median(t / s for t, s in zip(values, times["SAC"]))
        result[name] = entry
    return result, {"models": models, "errors": errors}


def learner_section(
    n_agents: int, hidden: int, batch: int, steps: int, rounds: int, warmup: int, threads: int
) -> dict[str, Any]:
    """One gradient step of HMCD, MASAC, MADDPG, SAL against SB3 SAC (same sizes, same process)."""
    module, note = bench_learner_module()
    if module is None:
        return {"status": "skipped", "note": note}
    used = set_threads(threads)
    if note == "main-only":
        buffer = io.StringIO()
        argv = sys.argv
        sys.argv = ["bench_learner", "--n-agents", str(n_agents), "--rounds", str(rounds), "--steps", str(steps)]
        try:
            with contextlib.redirect_stdout(buffer):
                module.main()
        finally:
            sys.argv = argv
        return {"status": "ok", "format": "text", "output": buffer.getvalue(), "torch_threads": used}
    results, extra = _interleaved(module, ["SAC", *ALGORITHMS], n_agents, hidden, batch, steps, rounds, warmup)
    return {
        "status": "ok" if "HMCD" in results else "error",
        "n_agents": n_agents,
        "hidden": hidden,
        "batch": batch,
        "steps_per_timing": steps,
        "rounds": rounds,
        "torch_threads": used,
        "learners": results,
        "errors": extra["errors"],
        "_models": extra["models"],
    }


def matmul_gflops(size: int = 1024, seconds: float = 1.0, repeats: int = 5) -> dict[str, Any]:
    """fp32 ``size x size @ size x size`` torch matmul throughput (GFLOP/s, ``2 size^3`` per product)."""
    import torch

    a, b = torch.randn(size, size), torch.randn(size, size)
    for _ in range(3):
        a @ b
    start = time.perf_counter()
    count = 0
    while time.perf_counter() - start < seconds / repeats:
        a @ b
        count += 1
    per_batch = max(1, count)
    rates = []
    for _ in range(repeats):
        begin = time.perf_counter()
        for _ in range(per_batch):
            a @ b
        rates.append(2.0 * size**3 * per_batch / (time.perf_counter() - begin) / 1e9)
    return {
        "size": size,
        "gflops": statistics.median(rates),
        "gflops_max": max(rates),
        "repeats": rates,
        "torch_threads": torch.get_num_threads(),
    }


def flops_section(learner: dict[str, Any], matmul: dict[str, Any], batch: int) -> dict[str, Any]:
    """FLOPs of one HMCD (and SAC) gradient step (FlopCounterMode) over its measured time."""
    from torch.utils.flop_counter import FlopCounterMode

    if learner.get("status") != "ok" or "_models" not in learner:
        return {"status": "skipped", "note": "needs the learner timing (bench_learner build/time_steps)"}
    out: dict[str, Any] = {"status": "ok", "matmul_gflops": matmul["gflops"]}
    for name in ("HMCD", "SAC"):
        model = learner["_models"].get(name)
        if model is None:
            continue
        with FlopCounterMode(display=False) as counter:
            model.train(gradient_steps=1, batch_size=batch)
        flops = int(counter.get_total_flops())
        seconds = learner["learners"][name]["ms_per_step"] / 1e3
        achieved = flops / seconds / 1e9
        out[name] = {
            "flops_per_step": flops,
            "gflops_achieved": achieved,
            "fraction_of_matmul": achieved / matmul["gflops"],
        }
    return out


def learner_scaling_section(
    n_agents: list[int], hidden: int, batch: int, steps: int, rounds: int, threads: int
) -> dict[str, Any]:
    """HMCD and SAC gradient-step cost over the number of UAVs."""
    module, note = bench_learner_module()
    if module is None or note == "main-only":
        return {"status": "skipped", "note": note or "bench_learner has no build()/time_steps()"}
    set_threads(threads)
    points = []
    for n in n_agents:
        results, extra = _interleaved(module, ["SAC", "HMCD"], n, hidden, batch, steps, rounds, warmup=5)
        points.append(
            {
                "n_agents": n,
                **{name: {k: v for k, v in r.items() if k != "repeats_ms"} for name, r in results.items()},
                "errors": extra["errors"],
            }
        )
    return {"status": "ok", "points": points}


def memory_section(timesteps: int, buffer_size: int, learning_starts: int, timeout_s: float) -> dict[str, Any]:
    """Peak RSS of a short training run in a fresh process (``benchmarks.memory_probe``)."""
    command = [
        sys.executable,
        "-m",
        "benchmarks.memory_probe",
        "--timesteps",
        str(timesteps),
        "--buffer-size",
        str(buffer_size),
        "--learning-starts",
        str(learning_starts),
    ]
    try:
        done = subprocess.run(
            command,
            capture_output=True,
            text=True,
            timeout=timeout_s,
            check=False,
            cwd=Path(__file__).resolve().parent.parent,
        )
    except subprocess.TimeoutExpired:
        return {"status": "error", "note": f"memory probe exceeded {timeout_s} s", "command": " ".join(command)}
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    if done.returncode != 0 or not lines:
        return {"status": "error", "note": (done.stderr or done.stdout)[-2000:], "command": " ".join(command)}
    return {"status": "ok", **json.loads(lines[-1]), "command": " ".join(command[1:])}
