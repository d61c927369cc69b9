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


class EnvLoop:
    """``gymnasium.make("StarRisUvaa-v0", **overrides)`` (wrappers included) stepping one fixed action.

    The action is uniform in ``[-1, 1]`` (seeded); the env is reset when an episode ends, and the
    resets count in the time (one per ``horizon`` steps), as they do in training.

    :param overrides: ScenarioConfig fields.
    :param seed: seeds the env and the action.
    """

    def __init__(self, overrides: dict[str, Any], seed: int = 0) -> None:
        import gymnasium

        import star_ris_uvaa

        self.env = gymnasium.make(star_ris_uvaa.ENV_ID, **overrides)
        self.env.reset(seed=seed)
        shape = self.env.action_space.shape or ()
        self.action = np.random.default_rng(seed).uniform(-1.0, 1.0, shape).astype(np.float32)

    def rate(self, count: int) -> float:
        """Steps/s over ``count`` steps."""
        env, action = self.env, self.action
        start = time.perf_counter()
        for _ in range(count):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return count / (time.perf_counter() - start)


def interleaved_steps_per_second(
    cases: dict[str, dict[str, Any]], steps: dict[str, int], repeats: int, warmup: int = 200
) -> dict[str, dict[str, Any]]:
    """Steps/s of several env configs, timed round robin so that a burst of load hits all alike.

    :param cases: name -> ScenarioConfig fields.
    :param steps: name -> timed steps per repeat.
    :param repeats: rounds; each round times every case once.
    :param warmup: untimed steps per case first.
    :return: name -> ``steps_per_s`` (median/min/max/repeats), ``us_per_step`` at the median, sizes.
    """
    loops = {name: EnvLoop(overrides) for name, overrides in cases.items()}
    for name, loop in loops.items():
        loop.rate(min(warmup, steps[name]))
    rates: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(repeats):
        for name, loop in loops.items():
            rates[name].append(loop.rate(steps[name]))
    out = {}
    for name, values in rates.items():
        median = statistics.median(values)
        summary = {"median": median, "min": min(values), "max": max(values), "repeats": values}
        out[name] = {"steps_per_s": summary, "us_per_step": 1e6 / median, "steps": steps[name], "config": cases[name]}
        loops[name].env.close()
    return out


def env_steps_per_second(
    overrides: dict[str, Any], steps: int, repeats: int, warmup: int = 200, seed: int = 0
) -> dict[str, Any]:
    """Steps/s of one env config (see :class:`EnvLoop`): median, min and max over ``repeats`` of ``steps``."""
    loop = EnvLoop(overrides, seed)
    loop.rate(warmup)
    rates = timed_repeats(lambda: loop.rate(steps), repeats)
    loop.env.close()
    return {"steps_per_s": rates, "us_per_step": 1e6 / rates["median"], "steps": steps, "config": overrides}
