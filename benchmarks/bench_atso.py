"""ATSO (Algorithm 1) cost per slot: the numba kernel alone and its numpy reference, on real slots.

The slots' problems are captured from an env episode at the given config (the controller's sweep
is wrapped to record its inputs), so both kernels see the channels, warm starts and uniforms the
env produces. Both run on identical copies of each input; the suite also records whether they made
the same choices and how far their objectives differ.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np


def capture_sweeps(overrides: dict[str, Any], slots: int, seed: int = 0) -> list[tuple[Any, ...]]:
    """Inputs of ``slots`` consecutive ATSO sweeps of a ``StarRisUvaa-v0`` episode (random actions)."""
    import gymnasium

    import star_ris_uvaa
    from star_ris_uvaa.ris_control import atso

    captured: list[tuple[Any, ...]] = []
    kernel = atso.atso_sweep

    def recording(*args: Any) -> tuple[float, float]:
        captured.append(tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args))
        return kernel(*args)

    atso.atso_sweep = recording  # type: ignore[assignment]  # what AtsoController.kernel() runs on the fast path, recorded
    try:
        env = gymnasium.make(star_ris_uvaa.ENV_ID, **{**overrides, "ris_controller": "atso", "fast_path": True})
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        while len(captured) < slots:
            if env.step(rng.uniform(-1.0, 1.0, env.action_space.shape))[3]:
                env.reset()
    finally:
        atso.atso_sweep = kernel
    return captured


def _fresh(args: tuple[Any, ...]) -> tuple[Any, ...]:
    """A copy of the sweep's inputs (it updates ``split``, ``phase_r``, ``phase_t`` in place)."""
    return tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)


def time_sweep(sweep: Any, inputs: list[tuple[Any, ...]], repeats: int) -> dict[str, Any]:
    """Microseconds per sweep (median over repeats of the mean over ``inputs``)."""
    per_repeat = []
    for _ in range(repeats):
        copies = [_fresh(args) for args in inputs]
        start = time.perf_counter()
        for args in copies:
            sweep(*args)
        per_repeat.append((time.perf_counter() - start) / len(copies) * 1e6)
    return {
        "us_per_slot": statistics.median(per_repeat),
        "us_min": min(per_repeat),
        "repeats": per_repeat,
        "slots": len(inputs),
    }


def agreement(inputs: list[tuple[Any, ...]]) -> dict[str, Any]:
    """Run kernel and reference on identical inputs: same choices? largest objective difference?"""
    from star_ris_uvaa.ris_control import atso_sweep, atso_sweep_reference

    same, worst = 0, 0.0
    for args in inputs:
        fast, reference = _fresh(args), _fresh(args)
        best_fast, _ = atso_sweep(*fast)
        best_ref, _ = atso_sweep_reference(*reference)
        same += all(np.allclose(a, b, rtol=0.0, atol=1e-12) for a, b in zip(fast[6:9], reference[6:9]))
        worst = max(worst, abs(best_fast - best_ref) / max(abs(best_ref), 1e-300))
    return {"slots": len(inputs), "same_choices": same, "objective_max_rel_diff": worst}


def atso_section(overrides: dict[str, Any], slots: int, reference_slots: int, repeats: int) -> dict[str, Any]:
    """The ATSO section of the suite."""
    from star_ris_uvaa.ris_control import AtsoController, atso_sweep, atso_sweep_reference

    inputs = capture_sweeps(overrides, slots)
    atso_sweep(*_fresh(inputs[0]))  # compile / load the cache outside the timing
    kernel = time_sweep(atso_sweep, inputs, repeats)
    reference = time_sweep(atso_sweep_reference, inputs[:reference_slots], max(1, repeats // 2))
    controller = AtsoController(amplitude_candidates=inputs[0][14].size, phase_candidates=inputs[0][15].size)
    return {
        "n_elements": int(inputs[0][0].size),
        "candidates_per_element": controller.candidates_per_element,
        "objective": "paper_power" if inputs[0][16] else "sum_rate",
        "kernel": kernel,
        "reference": reference,
        "speedup": reference["us_per_slot"] / kernel["us_per_slot"],
        "agreement": agreement(inputs[: max(reference_slots, 1)]),
    }
