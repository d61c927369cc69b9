"""Shared helpers of the benchmark suite: machine description, load, robust timing, env throughput.

Every figure of a run is measured in that run on that machine. Timings on a shared 2-core machine
fluctuate, so each is repeated and the **median** over repeats is the headline (the best repeat is
kept beside it); the 1-minute load average is recorded before and after every section.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np


def load_average() -> list[float]:
    """The 1, 5 and 15 minute load averages (``os.getloadavg``; empty where unsupported)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def cpu_model() -> str:
    """The CPU model name from ``/proc/cpuinfo`` (``platform.processor()`` is often empty on Linux)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_info() -> dict[str, Any]:
    """Machine name, processor, core count and library versions of this run."""
    import numba
    import scipy

    info: dict[str, Any] = {
        "node": platform.node(),
        "processor": platform.processor(),
        "cpu_model": cpu_model(),
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
    }
    try:
        import torch

        info["torch"] = torch.__version__
        info["torch_threads"] = torch.get_num_threads()
    except ImportError:  # pragma: no cover - torch is a dependency
        info["torch"] = None
    return info


def timed_repeats(run: Callable[[], float], repeats: int) -> dict[str, Any]:
    """Call ``run`` (which returns one measured rate or time) ``repeats`` times; median, best and all."""
    values = [float(run()) for _ in range(repeats)]
    return {"median": statistics.median(values), "min": min(values), "max": max(values), "repeats": values}


def env_steps_per_second(
    overrides: dict[str, Any], steps: int, repeats: int, warmup: int = 200, seed: int = 0
) -> dict[str, Any]:
    """Steps/s of ``gymnasium.make("StarRisUvaa-v0", **overrides)`` (wrappers included).

    A fixed random action (uniform in ``[-1, 1]``, seeded) is stepped in a loop after ``warmup``
    untimed steps; the env is reset when an episode ends, and the resets count in the time (one per
    ``horizon`` steps), as they do in training.

    :param overrides: ScenarioConfig fields.
    :param steps: timed steps per repeat.
    :param repeats: timed repeats.
    :return: ``steps_per_s`` (median/min/max/repeats) and ``us_per_step`` at the median.
    """
    import gymnasium

    import star_ris_uvaa

    env = gymnasium.make(star_ris_uvaa.ENV_ID, **overrides)
    env.reset(seed=seed)
    action = np.random.default_rng(seed).uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)

    def loop(count: int) -> float:
        start = time.perf_counter()
        for _ in range(count):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return count / (time.perf_counter() - start)

    loop(warmup)
    rates = timed_repeats(lambda: loop(steps), repeats)
    env.close()
    return {"steps_per_s": rates, "us_per_step": 1e6 / rates["median"], "steps": steps, "config": overrides}
