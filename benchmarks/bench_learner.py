"""Time one gradient step of HMCD, MASAC, MADDPG and SAL against Stable-Baselines3's SAC.

All learners see the same joint sizes (state ``3N + 4``, joint action ``4N``), hidden sizes, batch
size and device, and run in this one process, interleaved round by round so that drifts of the
machine hit them alike. The ratio of each round is taken against SAC's time in the same round and
the median over rounds is reported, with the ratio of the fastest rounds (robust to a busy machine)
and the load average before and after.

Usage::

    python -m benchmarks.bench_learner                       # N = 8, hidden 256, batch 256, CPU
    python -m benchmarks.bench_learner --n-agents 4 --device cuda --rounds 5

The goal of issue 3: HMCD at N = 8, hidden 256, batch 256 costs at most 4x SAC's step on the CPU.

The suite (:mod:`benchmarks.run_all`) takes its ``learner``, ``flops`` and ``learner_scaling`` sections from
:func:`learner_section`, :func:`flops_section` and :func:`learner_scaling_section` here.

The learners are :data:`LEARNERS`, by class name. This script also runs where rl_zoo3 is not installed
(``benchmarks/device/check.sh``), so it imports the classes from :mod:`sb3_hmcd` rather than the registry
:mod:`experiments.algorithms` (which reads ``sb3_hmcd.zoo``); ``tests/test_benchmarks.py`` checks that both
name the same learners in the same order.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from experiments.cli import plain_text
from sb3_hmcd import HMCD, MADDPG, MASAC, SAL

GOAL_RATIO = 4.0
#: The learners timed against SB3's SAC, by class name (the labels of ``experiments.algorithms.LEARNERS``).
LEARNERS: dict[str, type[OffPolicyAlgorithm]] = {cls.__name__: cls for cls in (HMCD, MASAC, MADDPG, SAL)}


class JointSizesEnv(gym.Env):
    """Random states and per-agent rewards with the STAR-RIS environment's sizes and attributes."""

    def __init__(self, n_agents: int):
        super().__init__()
        self.observation_space = spaces.Box(-1.0, 1.0, (3 * n_agents + 4,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (4 * n_agents,), np.float32)
        self.n_agents = n_agents
        self.agent_action_dim = 4
        self.observation_layout = {"per_agent": 3, "shared": 4}
        self.velocity_guidance = {"action_index": 1, "v_min": 0.0, "v_max": 20.0, "v_me": 10.21, "sigma": 1.0}

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        rewards = self.np_random.standard_normal(self.n_agents)
        return self.observation_space.sample(), float(rewards.mean()), False, False, {"agent_rewards": rewards}


def build(name: str, n_agents: int, hidden: int, batch: int, device: str, fill: int) -> BaseAlgorithm:
    """One learner with a replay buffer holding ``fill`` random transitions."""
    env = JointSizesEnv(n_agents)
    common: dict[str, Any] = dict(
        batch_size=batch,
        buffer_size=max(fill, batch),
        learning_starts=0,
        policy_kwargs=dict(net_arch=[hidden, hidden]),
        device=device,
        seed=0,
    )
    classes: dict[str, type[OffPolicyAlgorithm]] = {"SAC": SAC, **LEARNERS}
    model = classes[name]("MlpPolicy", env, **common)
    model.set_logger(Logger(folder=None, output_formats=[]))
    buffer = model.replay_buffer
    assert buffer is not None
    rng = np.random.default_rng(0)
    obs_dim, act_dim = 3 * n_agents + 4, 4 * n_agents
    for _ in range(fill):
        rewards = rng.standard_normal(n_agents)
        buffer.add(
            rng.uniform(-1, 1, (1, obs_dim)).astype(np.float32),
            rng.uniform(-1, 1, (1, obs_dim)).astype(np.float32),
            rng.uniform(-1, 1, (1, act_dim)).astype(np.float32),
            np.array([rewards.mean()]),
            np.array([False]),
            [{"agent_rewards": rewards}],
        )
    return model


def time_steps(model: BaseAlgorithm, steps: int, device: str, clock: str = "wall") -> float:
    """
    Milliseconds per gradient step over ``steps`` steps.

    :param clock: ``"wall"`` (elapsed time) or ``"cpu"`` (CPU time of this process, all threads: less
        sensitive to other processes on a shared machine, but it counts busy-waiting threads).
    """
    timer = time.perf_counter if clock == "wall" else time.process_time
    if device.startswith("cuda"):
        th.cuda.synchronize()
    start = timer()
    model.train(gradient_steps=steps, batch_size=model.batch_size)  # type: ignore[attr-defined]
    if device.startswith("cuda"):
        th.cuda.synchronize()
    return (timer() - start) / steps * 1e3


def set_threads(threads: int) -> int:
    """``torch.set_num_threads`` (0 leaves it) and the count in use."""
    if threads > 0:
        th.set_num_threads(threads)
    return th.get_num_threads()


def _interleaved(
    names: list[str], n_agents: int, hidden: int, batch: int, steps: int, rounds: int, warmup: int
) -> tuple[dict[str, Any], dict[str, Any]]:
    """ms per gradient step of each learner, interleaved round by round; ratios to SAC per round."""
    models, errors = {}, {}
    for name in names:
        try:
            models[name] = build(name, n_agents, hidden, batch, "cpu", fill=4 * batch)
            time_steps(models[name], warmup, "cpu")
        except Exception as error:  # an unfinished algorithm must not sink the whole suite
            errors[name] = f"{type(error).__name__}: {error}"
    times: dict[str, list[float]] = {name: [] for name in models}
    order = list(models)
    for index in range(rounds):
        for name in order[index % len(order) :] + order[: index % len(order)]:
            times[name].append(float(time_steps(models[name], steps, "cpu")))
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
    """One gradient step of every learner of :data:`LEARNERS` against SB3 SAC (same sizes, same process)."""
    used = set_threads(threads)
    results, extra = _interleaved(["SAC", *LEARNERS], n_agents, hidden, batch, steps, rounds, warmup)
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
    a, b = th.randn(size, size), th.randn(size, size)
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
        "torch_threads": th.get_num_threads(),
    }


def flops_section(learner: dict[str, Any], matmul: dict[str, Any], batch: int) -> dict[str, Any]:
    """FLOPs of one HMCD (and SAC) gradient step (FlopCounterMode) over its measured time."""
    from torch.utils.flop_counter import FlopCounterMode

    if learner.get("status") != "ok" or "_models" not in learner:
        return {"status": "skipped", "note": "needs the learner section's timing"}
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
    set_threads(threads)
    points = []
    for n in n_agents:
        results, extra = _interleaved(["SAC", "HMCD"], n, hidden, batch, steps, rounds, warmup=5)
        points.append(
            {
                "n_agents": n,
                **{name: {k: v for k, v in r.items() if k != "repeats_ms"} for name, r in results.items()},
                "errors": extra["errors"],
            }
        )
    return {"status": "ok", "points": points}


def main() -> None:
    parser = argparse.ArgumentParser(
        description=plain_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--n-agents", type=int, default=8)
    parser.add_argument("--hidden", type=int, default=256)
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--steps", type=int, default=20, help="gradient steps per timing")
    parser.add_argument("--rounds", type=int, default=9, help="interleaved timing rounds")
    parser.add_argument("--warmup", type=int, default=30, help="untimed gradient steps per learner")
    parser.add_argument("--threads", type=int, default=2, help="torch.set_num_threads (0: leave as is)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--algos", nargs="+", default=list(LEARNERS))
    parser.add_argument("--clock", choices=["wall", "cpu"], default="wall", help="elapsed or process CPU time")
    args = parser.parse_args()
    if args.threads > 0:
        th.set_num_threads(args.threads)

    load_start = os.getloadavg()[0]
    names = ["SAC", *args.algos]
    models = {
        name: build(name, args.n_agents, args.hidden, args.batch, args.device, fill=4 * args.batch) for name in names
    }
    for model in models.values():
        time_steps(model, args.warmup, args.device)
    times: dict[str, list[float]] = {name: [] for name in names}
    for round_index in range(args.rounds):
        order = names[round_index % len(names) :] + names[: round_index % len(names)]
        for name in order:
            times[name].append(time_steps(models[name], args.steps, args.device, args.clock))

    load_end = os.getloadavg()[0]
    print(
        f"one gradient step, N={args.n_agents} (state {3 * args.n_agents + 4}, joint action {4 * args.n_agents}), "
        f"hidden {args.hidden}, batch {args.batch}, device {args.device}, torch threads {th.get_num_threads()}, "
        f"{args.rounds} rounds x {args.steps} steps, {args.clock} clock, "
        f"load average {load_start:.2f} -> {load_end:.2f} on {os.cpu_count()} CPUs"
    )
    header = f"{'learner':<8} {'ms/step median':>15} {'ms/step min':>12} {'updates/s':>10}"
    print(f"{header} {'x SAC median':>13} {'x SAC min':>10}")
    ratios = {name: statistics.median(t / s for t, s in zip(times[name], times["SAC"])) for name in names}
    for name in names:
        best = min(times[name]) / min(times["SAC"])
        median = statistics.median(times[name])
        print(
            f"{name:<8} {median:>15.2f} {min(times[name]):>12.2f} {1e3 / median:>10.1f} "
            f"{ratios[name]:>13.2f} {best:>10.2f}"
        )
    if "HMCD" in ratios:
        verdict = "meets" if ratios["HMCD"] <= GOAL_RATIO else "misses"
        print(f"HMCD / SAC = {ratios['HMCD']:.2f} (median of rounds): {verdict} the goal of <= {GOAL_RATIO:.0f}x")
    if load_end > 0.5 * (os.cpu_count() or 1) + 0.5:
        print("warning: the machine was busy (load average above); timings are unreliable, rerun when idle")


if __name__ == "__main__":
    main()
