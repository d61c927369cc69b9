"""Run the whole benchmark suite and write ``benchmarks/results/<date>.json`` and ``<date>.md``.

Usage::

    python -m benchmarks.run_all            # full suite (make bench), about 5-10 minutes on 2 cores
    python -m benchmarks.run_all --quick    # smoke version, about a minute; writes <date>-quick.*
    python -m benchmarks.run_all --sections env atso naive --out /tmp/bench

Every figure is measured in this run, on this machine; the report names the machine, its core
count and the load average at the start and end (other processes share the cores: re-run when the
load is high). See docs/performance.md for the goals and how to read the tables.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from experiments.cli import plain_text

from .common import env_steps_per_second, load_average, machine_info

SCHEMA_VERSION = 1
SECTIONS = (
    "env",
    "breakdown",
    "atso",
    "naive",
    "learner",
    "flops",
    "learner_shipped",
    "training",
    "learner_scaling",
    "scaling",
    "memory",
    "parallel",
)
RESULTS_DIR = Path(__file__).resolve().parent / "results"

FULL_PLAN: dict[str, Any] = {
    "env_steps": 1000,
    "env_repeats": 15,
    "reference_steps": 250,
    "breakdown_calls": 100,
    "breakdown_repeats": 15,
    "atso_slots": 300,
    "atso_reference_slots": 20,
    "atso_repeats": 5,
    "naive_repeats": 5,
    "learner_n_agents": 8,
    "learner_hidden": 256,
    "learner_batch": 256,
    "learner_steps": 10,
    "learner_rounds": 9,
    "learner_warmup": 20,
    "torch_threads": 2,
    "shipped_hidden": 64,
    "shipped_threads": 1,
    "training_slots": 100,
    "training_rounds": 5,
    "training_warmup": 20,
    "learner_scaling_n": [4, 8, 16, 32],
    "learner_scaling_rounds": 5,
    "learner_scaling_steps": 3,
    "scaling_n_uavs": [4, 8, 16, 32],
    "scaling_n_elements": [60, 100, 256, 1024],
    "scaling_steps": 1000,
    "scaling_repeats": 7,
    "scaling_full_grid": True,
    "scaling_candidates": [3, 5, 7],
    "memory_timesteps": 300,
    "memory_learning_starts": 256,
    "memory_buffer_size": 100_000,
    "memory_timeout_s": 300,
    "parallel_steps": 1000,
    "parallel_repeats": 3,
}
QUICK_PLAN: dict[str, Any] = {
    **FULL_PLAN,
    "env_steps": 400,
    "env_repeats": 5,
    "reference_steps": 100,
    "breakdown_calls": 50,
    "breakdown_repeats": 5,
    "atso_slots": 60,
    "atso_reference_slots": 5,
    "atso_repeats": 3,
    "naive_repeats": 2,
    "learner_steps": 3,
    "learner_rounds": 2,
    "learner_warmup": 2,
    "training_slots": 20,
    "training_rounds": 1,
    "training_warmup": 2,
    "learner_scaling_n": [4, 8],
    "learner_scaling_rounds": 1,
    "learner_scaling_steps": 2,
    "scaling_n_uavs": [4, 8, 16],
    "scaling_n_elements": [60, 256],
    "scaling_steps": 300,
    "scaling_repeats": 1,
    "scaling_full_grid": False,
    "scaling_candidates": [],
    "memory_timesteps": 270,
    "memory_learning_starts": 256,
    "memory_buffer_size": 20_000,
    "parallel_steps": 200,
    "parallel_repeats": 1,
}

GOALS = (
    (
        "env steps/s at the defaults (atso, fast path, median)",
        ">= 5000",
        "env",
        ("atso", "steps_per_s", "median"),
        lambda v: v >= 5000,
    ),
    ("env step speed-up over the naive step", ">= 50x", "naive", ("speedup_vs_naive",), lambda v: v >= 50),
    (
        "HMCD gradient step / SAC (N=8, hidden 256, batch 256)",
        "<= 4x",
        "learner",
        ("learners", "HMCD", "x_sac"),
        lambda v: v <= 4,
    ),
    ("HMCD step FLOP/s / fp32 matmul FLOP/s", ">= 0.4", "flops", ("HMCD", "fraction_of_matmul"), lambda v: v >= 0.4),
    ("env step cost exponent in N_S (marginal)", "<= 1", "scaling", ("exponent_n_elements",), lambda v: v <= 1.05),
    (
        "env step cost exponent in ATSO candidates (marginal)",
        "<= 1",
        "scaling",
        ("exponent_candidates",),
        lambda v: v <= 1.05,
    ),
    ("env step cost exponent in N_M (marginal)", "<= 2", "scaling", ("exponent_n_uavs",), lambda v: v <= 2.05),
)
"""(name, target, section, path to the measured value, test). The exponent tests allow 0.05 of timing noise."""


def _lookup(section: dict[str, Any] | None, path: tuple[str, ...]) -> float | None:
    value: Any = section
    for key in path:
        if not isinstance(value, dict) or key not in value:
            return None
        value = value[key]
    return float(value) if isinstance(value, (int, float)) else None


def evaluate_goals(sections: dict[str, Any]) -> list[dict[str, Any]]:
    """Each goal with its measured value and whether it is met (``None`` where not measured)."""
    goals = []
    for name, target, section, path, test in GOALS:
        value = _lookup(sections.get(section), path)
        goals.append(
            {
                "name": name,
                "target": target,
                "section": section,
                "measured": value,
                "met": None if value is None else bool(test(value)),
            }
        )
    return goals


def _run_section(name: str, plan: dict[str, Any], base: dict[str, Any], done: dict[str, Any]) -> dict[str, Any]:
    from . import bench_atso, bench_env, bench_memory

    p = plan
    if name == "env":
        return bench_env.throughput_section(base, p["env_steps"], p["env_repeats"], p["reference_steps"])
    if name == "breakdown":
        return bench_env.breakdown_section(base, p["breakdown_calls"], p["breakdown_repeats"])
    if name == "atso":
        return bench_atso.atso_section(base, p["atso_slots"], p["atso_reference_slots"], p["atso_repeats"])
    if name == "naive":
        env = done.get("env", {}).get("atso")
        if env is None:
            env = env_steps_per_second({**base, "ris_controller": "atso"}, p["env_steps"], p["env_repeats"])
        return bench_env.naive_section(base, env["us_per_step"], p["naive_repeats"])
    if name == "training":
        from . import bench_learner, bench_training

        return bench_training.training_section(
            list(bench_learner.LEARNERS),
            p["training_slots"],
            p["training_rounds"],
            p["training_warmup"],
            p["shipped_threads"],
        )
    if name in ("learner", "flops", "learner_scaling", "learner_shipped"):
        from . import bench_learner  # torch and the algorithms: only for these sections

        if name == "learner_shipped":
            return bench_learner.learner_section(
                p["learner_n_agents"],
                p["shipped_hidden"],
                p["learner_batch"],
                p["learner_steps"],
                p["learner_rounds"],
                p["learner_warmup"],
                p["shipped_threads"],
            )

        if name == "learner_scaling":
            return bench_learner.learner_scaling_section(
                p["learner_scaling_n"],
                p["learner_hidden"],
                p["learner_batch"],
                p["learner_scaling_steps"],
                p["learner_scaling_rounds"],
                p["torch_threads"],
            )
        learned = done.get("learner") or bench_learner.learner_section(
            p["learner_n_agents"],
            p["learner_hidden"],
            p["learner_batch"],
            p["learner_steps"],
            p["learner_rounds"],
            p["learner_warmup"],
            p["torch_threads"],
        )
        if name == "learner":
            return learned
        return bench_learner.flops_section(learned, bench_learner.matmul_gflops(), p["learner_batch"])
    if name == "scaling":
        return bench_env.scaling_section(
            base,
            p["scaling_n_uavs"],
            p["scaling_n_elements"],
            p["scaling_steps"],
            p["scaling_repeats"],
            p["scaling_full_grid"],
            p["scaling_candidates"],
        )
    if name == "memory":
        return bench_memory.memory_section(
            p["memory_timesteps"], p["memory_buffer_size"], p["memory_learning_starts"], p["memory_timeout_s"]
        )
    if name == "parallel":
        return bench_env.parallel_section(base, p["parallel_steps"], p["parallel_repeats"])
    raise ValueError(f"unknown section {name!r}; sections are {list(SECTIONS)}")


def run(
    sections: tuple[str, ...] | list[str] = SECTIONS,
    quick: bool = False,
    overrides: dict[str, Any] | None = None,
    plan: dict[str, Any] | None = None,
    progress: Callable[[str], None] = print,
    command: str = "benchmarks.run_all.run()",
) -> dict[str, Any]:
    """Run the named sections; the results as a JSON-ready dict (see :func:`validate`).

    :param sections: which sections, in :data:`SECTIONS` order.
    :param quick: use :data:`QUICK_PLAN` (sizes of the smoke run) instead of :data:`FULL_PLAN`.
    :param overrides: ScenarioConfig fields of the base env (default: the paper's defaults).
    :param plan: overrides of the plan's sizes.
    :param progress: receives one line per section started and finished.
    :param command: how the run was started, for the report.
    """
    chosen = [name for name in SECTIONS if name in sections]
    unknown = set(sections) - set(SECTIONS)
    if unknown:
        raise ValueError(f"unknown sections {sorted(unknown)}; sections are {list(SECTIONS)}")
    full_plan = {**(QUICK_PLAN if quick else FULL_PLAN), **(plan or {})}
    base = dict(overrides or {})
    start, load_start = time.perf_counter(), load_average()
    done: dict[str, Any] = {}
    for name in chosen:
        progress(f"[bench] {name} ... (load {load_average()})")
        begin = time.perf_counter()
        try:
            done[name] = _run_section(name, full_plan, base, done)
        except Exception as error:  # report and go on: one broken section must not lose the others
            done[name] = {"status": "error", "note": f"{type(error).__name__}: {error}"}
        done[name].setdefault("status", "ok")
        done[name]["seconds"] = time.perf_counter() - begin
        done[name]["load_after"] = done[name].get("load_after", load_average())
        progress(f"[bench] {name}: {done[name]['status']} in {done[name]['seconds']:.1f} s")
    for section in done.values():
        section.pop("_models", None)  # live learners, not results
    results = {
        "schema_version": SCHEMA_VERSION,
        "date": datetime.date.today().isoformat(),
        "timestamp": datetime.datetime.now().isoformat(timespec="seconds"),
        "command": command,
        "quick": quick,
        "machine": machine_info(),
        "load_start": load_start,
        "load_end": load_average(),
        "wall_s": time.perf_counter() - start,
        "base_config": base,
        "plan": full_plan,
        "sections": done,
        "goals": evaluate_goals(done),
    }
    validate(results)
    return results


REQUIRED = {
    "schema_version": int,
    "date": str,
    "timestamp": str,
    "command": str,
    "quick": bool,
    "machine": dict,
    "load_start": list,
    "load_end": list,
    "wall_s": float,
    "base_config": dict,
    "plan": dict,
    "sections": dict,
    "goals": list,
}
MACHINE_REQUIRED = {"node": str, "processor": str, "cpu_model": str, "cores": int, "python": str, "numpy": str}


def validate(results: dict[str, Any]) -> None:
    """Check the result layout; raise ``ValueError`` naming the first problem."""
    for key, kind in {**REQUIRED}.items():
        if not isinstance(results.get(key), kind):
            raise ValueError(f"results[{key!r}] must be {kind.__name__}, got {type(results.get(key)).__name__}")
    for key, kind in MACHINE_REQUIRED.items():
        if not isinstance(results["machine"].get(key), kind):
            raise ValueError(f"results['machine'][{key!r}] must be {kind.__name__}")
    for name, section in results["sections"].items():
        if name not in SECTIONS:
            raise ValueError(f"unknown section {name!r}")
        if section.get("status") not in ("ok", "skipped", "error") or not isinstance(section.get("seconds"), float):
            raise ValueError(f"section {name!r} needs a status in ok/skipped/error and its seconds")
    for goal in results["goals"]:
        if set(goal) != {"name", "target", "section", "measured", "met"}:
            raise ValueError(f"goal entries need name, target, section, measured, met; got {sorted(goal)}")
    json.dumps(results)  # must serialise


def write(results: dict[str, Any], out_dir: Path = RESULTS_DIR) -> tuple[Path, Path]:
    """Write ``<date>[-quick].json`` and ``.md`` into ``out_dir``; return both paths."""
    from .report import render

    out_dir.mkdir(parents=True, exist_ok=True)
    stem = results["date"] + ("-quick" if results["quick"] else "")
    json_path, md_path = out_dir / f"{stem}.json", out_dir / f"{stem}.md"
    tmp = json_path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    tmp.replace(json_path)
    md_path.write_text(render(results), encoding="utf-8")
    return json_path, md_path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=plain_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="smoke version (about a minute)")
    parser.add_argument("--sections", nargs="+", default=list(SECTIONS), choices=SECTIONS)
    parser.add_argument("--out", type=Path, default=RESULTS_DIR, help="output folder")
    args = parser.parse_args(argv)
    command = " ".join(["python -m benchmarks.run_all", *(sys.argv[1:] if argv is None else argv)])
    results = run(args.sections, quick=args.quick, command=command)
    json_path, md_path = write(results, args.out)
    print(f"[bench] wrote {json_path} and {md_path}")
    for goal in results["goals"]:
        print(f"[bench] goal {goal['name']}: target {goal['target']}, measured {goal['measured']}, met {goal['met']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
