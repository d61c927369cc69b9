"""Env throughput: controllers, reference path, naive step, scaling in N_M and N_S, parallel collection."""

from __future__ import annotations

import copy
import math
import statistics
import time
from typing import Any

import numpy as np

from .common import interleaved_steps_per_second, load_average

RIS_SHAPES = {60: (6, 10), 100: (10, 10), 256: (16, 16), 1024: (32, 32)}
"""``N_S`` -> (rows, cols) of the scaling grid."""


def throughput_section(base: dict[str, Any], steps: int, repeats: int, reference_steps: int) -> dict[str, Any]:
    """Steps/s at ``base`` with the atso, cophase and fixed controllers (fast path), atso under the exact array
    model (``array_model="exact"``), atso with the difference rewards (``difference_rewards=True``), atso in the
    residual frame on ``best_scripted`` (``residual_base``) and atso on the reference path, timed round robin
    (``repeats`` rounds of ``steps`` steps each, ``reference_steps`` on the reference)."""
    cases = {
        "atso": {**base, "ris_controller": "atso"},
        "cophase": {**base, "ris_controller": "cophase"},
        "fixed": {**base, "ris_controller": "fixed"},
        "atso_exact_array": {**base, "ris_controller": "atso", "array_model": "exact"},
        "atso_difference_rewards": {**base, "ris_controller": "atso", "difference_rewards": True},
        "atso_residual_best_scripted": {**base, "ris_controller": "atso", "residual_base": "best_scripted"},
        "atso_reference_path": {**base, "ris_controller": "atso", "fast_path": False},
    }
    counts = {name: reference_steps if name.endswith("reference_path") else steps for name in cases}
    results: dict[str, Any] = dict(interleaved_steps_per_second(cases, counts, repeats))
    results["load_after"] = load_average()
    results["fast_over_reference"] = (
        results["atso"]["steps_per_s"]["median"] / results["atso_reference_path"]["steps_per_s"]["median"]
    )
    results["exact_over_far_field"] = results["atso_exact_array"]["us_per_step"] / results["atso"]["us_per_step"]
    results["difference_over_plain"] = (
        results["atso_difference_rewards"]["us_per_step"] / results["atso"]["us_per_step"]
    )
    results["residual_over_plain"] = (
        results["atso_residual_best_scripted"]["us_per_step"] / results["atso"]["us_per_step"]
    )
    return results


def naive_section(base: dict[str, Any], env_us_per_step: float, repeats: int) -> dict[str, Any]:
    """Time the naive transcription of one slot (benchmarks.naive_step) and check it against the env."""
    import gymnasium

    import star_ris_uvaa

    from .naive_step import check_against_env, naive_slot, state_from_env

    env = gymnasium.make(star_ris_uvaa.ENV_ID, **{**base, "ris_controller": "atso"})
    env.reset(seed=0)
    action = np.random.default_rng(0).uniform(-1.0, 1.0, env.action_space.shape)
    for _ in range(3):
        env.step(action * 0.3)
    state = state_from_env(env)
    rng = env.unwrapped._simulator.rng  # type: ignore[attr-defined]
    cfg = env.unwrapped.config  # type: ignore[attr-defined]
    times = []
    for _ in range(repeats):
        generator = copy.deepcopy(rng)
        start = time.perf_counter()
        naive_slot(cfg, state, action, generator)
        times.append((time.perf_counter() - start) * 1e6)
    naive_us = statistics.median(times)
    compact = {
        **base,
        "uav_area_x_m": (1499.0, 1501.0),
        "uav_area_y_m": (1449.0, 1451.0),
        "uav_altitude_m": (60.0, 62.0),
    }
    checks = {"defaults": check_against_env(base), "compact_swarm": check_against_env(compact)}
    return {
        "naive_us_per_step": naive_us,
        "naive_repeats_us": times,
        "env_us_per_step": env_us_per_step,
        "speedup_vs_naive": naive_us / env_us_per_step,
        "checks": checks,
        "check_passed": checks["compact_swarm"]["rate_rel_diff"] < 1e-6 and checks["defaults"]["rate_rel_diff"] < 0.02,
        "check_tolerance": "rate within 1e-6 where the 181 x 360 quadrature converges (2 m swarm), "
        "within 2% at the defaults (100 m swarm, quadrature aliasing)",
    }


def _slope(xs: list[float], ys: list[float]) -> float:
    """Log-log slope between the two largest sizes: the marginal cost exponent."""
    return math.log(ys[-1] / ys[-2]) / math.log(xs[-1] / xs[-2])


def scaling_section(
    base: dict[str, Any],
    n_uavs: list[int],
    n_elements: list[int],
    steps: int,
    repeats: int,
    full_grid: bool,
    candidates: list[int],
) -> dict[str, Any]:
    """Env step cost over N_M x N_S (fast path, ATSO), and over the ATSO phase-candidate count.

    All configurations are timed round robin (``repeats`` rounds; ``steps * 60 / N_S`` steps per
    configuration and round); the cost of each is the median over rounds.
    """
    n_ref = 8 if 8 in n_uavs else n_uavs[0]  # the N_S sweep runs at N_M = n_ref
    s_ref = 60 if 60 in n_elements else n_elements[0]  # the N_M sweep runs at N_S = s_ref
    grid = (
        [(n, s) for n in n_uavs for s in n_elements]
        if full_grid
        else ([(n, s_ref) for n in n_uavs] + [(n_ref, s) for s in n_elements if s != s_ref])
    )
    cases: dict[str, dict[str, Any]] = {}
    counts: dict[str, int] = {}
    for n, s in grid:
        rows, cols = RIS_SHAPES[s]
        cases[f"{n}x{s}"] = {**base, "n_uavs": n, "ris_rows": rows, "ris_cols": cols}
        counts[f"{n}x{s}"] = max(20, int(steps * 60 / max(s, 60)))
    for n_p in candidates:
        cases[f"candidates{n_p}"] = {**base, "ris_rows": 16, "ris_cols": 16, "atso_phase_candidates": n_p}
        counts[f"candidates{n_p}"] = max(20, steps // 4)
    timed = interleaved_steps_per_second(cases, counts, repeats, warmup=50)

    def best_us(name: str) -> float:
        return 1e6 / timed[name]["steps_per_s"]["max"]

    points = [
        {
            "n_uavs": n,
            "n_elements": s,
            "us_per_step": timed[f"{n}x{s}"]["us_per_step"],
            "us_per_step_best": best_us(f"{n}x{s}"),
            "steps_per_s": timed[f"{n}x{s}"]["steps_per_s"]["median"],
        }
        for n, s in grid
    ]

    def cost(n: int, s: int) -> float:  # the exponents use the best round: the cost without contention
        return next(p["us_per_step_best"] for p in points if p["n_uavs"] == n and p["n_elements"] == s)

    uav_costs = [cost(n, s_ref) for n in n_uavs]
    element_costs = [cost(n_ref, s) for s in n_elements]
    n_a = int(base.get("atso_amplitude_candidates", 3))  # 3 split candidates by default
    candidate_points = [
        {
            "phase_candidates": n_p,
            "candidates_per_element": n_a * n_p * n_p,
            "us_per_step": timed[f"candidates{n_p}"]["us_per_step"],
            "us_per_step_best": best_us(f"candidates{n_p}"),
        }
        for n_p in candidates
    ]
    out: dict[str, Any] = {
        "points": points,
        "exponent_n_uavs": _slope([float(n) for n in n_uavs], uav_costs),
        "exponent_n_elements": _slope([float(s) for s in n_elements], element_costs),
        "candidates": candidate_points,
        "note": f"log-log slopes of the best round's cost between the two largest sizes (N_S = {s_ref} for N_M, "
        f"N_M = {n_ref} for N_S)",
    }
    if len(candidate_points) >= 2:
        out["exponent_candidates"] = _slope(
            [float(p["candidates_per_element"]) for p in candidate_points],
            [p["us_per_step_best"] for p in candidate_points],
        )
    return out


def _vec_rate(kind: str, n_envs: int, base: dict[str, Any], steps: int, repeats: int) -> dict[str, Any]:
    import gymnasium
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    import star_ris_uvaa

    def make() -> gymnasium.Env:
        return gymnasium.make(star_ris_uvaa.ENV_ID, **base)

    start = time.perf_counter()
    vec = SubprocVecEnv([make] * n_envs) if kind == "subproc" else DummyVecEnv([make] * n_envs)
    started = time.perf_counter() - start
    vec.seed(0)
    vec.reset()
    shape = (n_envs, *(vec.action_space.shape or ()))
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, shape).astype(np.float32)

    def loop(count: int) -> float:
        begin = time.perf_counter()
        for _ in range(count):
            vec.step(actions)
        return count * n_envs / (time.perf_counter() - begin)

    loop(min(100, steps))
    rates = [loop(steps) for _ in range(repeats)]
    vec.close()
    return {
        "vec_env": kind,
        "n_envs": n_envs,
        "transitions_per_s": statistics.median(rates),
        "repeats": rates,
        "startup_s": started,
    }


def parallel_section(base: dict[str, Any], steps: int, repeats: int) -> dict[str, Any]:
    """Transitions/s collected by DummyVecEnv and SubprocVecEnv with 1 and 2 envs."""
    runs = [_vec_rate(kind, n, base, steps, repeats) for kind in ("dummy", "subproc") for n in (1, 2)]
    best_dummy = max(r["transitions_per_s"] for r in runs if r["vec_env"] == "dummy")
    best_subproc = max(r["transitions_per_s"] for r in runs if r["vec_env"] == "subproc")
    return {
        "runs": runs,
        "subproc_over_dummy": best_subproc / best_dummy,
        "note": "SubprocVecEnv pays one pipe round trip per step; on 2 shared cores with a ~100 us step "
        "it cannot beat stepping in-process.",
    }


def breakdown_section(base: dict[str, Any], calls: int, repeats: int) -> dict[str, Any]:
    """Microseconds of each part of one fast-path step, each timed alone on the same slot.

    The parts do not add up exactly to ``env.step`` (the glue between them is only in the whole).
    """
    import gymnasium

    import star_ris_uvaa
    from star_ris_uvaa.fast import slot as fast_slot
    from star_ris_uvaa.ris_control import RisProblem, atso_sweep

    # Every timed part steps the same episode (round robin, calls x repeats each): a horizon it cannot
    # reach, since the envs refuse to step past it.
    env = gymnasium.make(star_ris_uvaa.ENV_ID, **{**base, "ris_controller": "atso", "horizon": 1_000_000})
    env.reset(seed=0)
    action = np.random.default_rng(0).uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
    for _ in range(5):
        env.step(action)
    sim = env.unwrapped._simulator  # type: ignore[attr-defined]
    fast = sim._fast
    physical = env.unwrapped.to_physical(action)  # type: ignore[attr-defined]
    rng = np.random.default_rng(1)
    normals = rng.standard_normal(fast.n_normals)
    before_args = sim._before_ris_arguments(physical, normals, 0.5, fast)
    _, _, block, _, _, _, _, cascade, direct, _, snr_scale, integral, _ = fast_slot.slot_before_ris(*before_args)
    problem = RisProblem(cascade, direct, snr_scale, sim.config.bandwidth_hz)
    controller = sim.controller
    configure = sim.ris_configure()  # the controller's kernel (the fast path's choice)
    ris = configure(problem, rng)
    state = controller._state
    sweep_args = controller.sweep_arguments(problem, *state, rng.random(problem.n_elements))

    def fresh_sweep_args() -> tuple[Any, ...]:  # the sweep updates split and phases in place
        return tuple(a.copy() if isinstance(a, np.ndarray) else a for a in sweep_args)

    after_args = (
        cascade,
        direct,
        ris.reflection_split,
        ris.reflection_phase,
        ris.transmission_phase,
        integral,
        fast.params,
        block,
    )
    parts: dict[str, Any] = {
        "env.step (wrappers)": lambda: env.step(action),
        "centralised env step": lambda: env.unwrapped.step(action),
        "simulator step": lambda: sim.step(physical),
        "standard normals": lambda: sim.rng.standard_normal(fast.n_normals),
        "slot_before_ris kernel": lambda: fast_slot.slot_before_ris(*before_args),
        "ATSO configure (controller)": lambda: configure(problem, rng),
        "ATSO sweep kernel": lambda: atso_sweep(*fresh_sweep_args()),
        "slot_after_ris kernel": lambda: fast_slot.slot_after_ris(*after_args),
    }
    times: dict[str, list[float]] = {name: [] for name in parts}
    for _ in range(repeats):  # round robin, so that a burst of load hits every part alike
        for name, call in parts.items():
            start = time.perf_counter()
            for _ in range(calls):
                call()
            times[name].append((time.perf_counter() - start) / calls * 1e6)
    return {
        "us_median": {name: statistics.median(t) for name, t in times.items()},
        "us_min": {name: min(t) for name, t in times.items()},
        "calls": calls,
        "repeats": repeats,
        "note": "each part timed alone on the same slot, round robin (the simulator and env steps keep "
        "stepping); the sweep timing includes copying its inputs; parts do not add up to the whole",
    }
