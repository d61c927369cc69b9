"""Markdown rendering of a benchmark run (the JSON written by ``benchmarks.run_all``)."""

from __future__ import annotations

from typing import Any


def _f(value: Any, digits: int = 3) -> str:
    """A table cell: thousands separators for large numbers, ``digits`` significant digits otherwise."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return f"{value:,}"
    if isinstance(value, float):
        size = abs(value)
        if size >= 10**digits:
            return f"{value:,.0f}"
        if size >= 1e-3 or size == 0.0:
            return f"{value:.{digits}g}"
        return f"{value:.{max(digits - 1, 1)}e}"
    return str(value)


def _table(header: list[str], rows: list[list[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_f(c) for c in row) + " |" for row in rows]
    return [*lines, ""]


def _skipped(name: str, section: dict[str, Any]) -> list[str] | None:
    if section.get("status") in ("skipped", "error"):
        return [f"*{name}: {section['status']}* - {section.get('note', '')}".strip(), ""]
    return None


def render(results: dict[str, Any]) -> str:
    """The Markdown report: machine, goals, then one table per section."""
    m = results["machine"]
    s = results["sections"]
    out = [
        f"# Benchmarks {results['date']}{' (quick)' if results['quick'] else ''}",
        "",
        f"Machine `{m['node']}`: {m['cpu_model']} ({m['processor'] or 'processor n/a'}), {m['cores']} cores; "
        f"Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}, torch {m.get('torch')}.",
        f"Load average (1/5/15 min) at start {results['load_start']}, at end {results['load_end']}. "
        f"Wall time {results['wall_s']:.0f} s. Command: `{results['command']}`.",
        "",
        "## Goals",
        "",
    ]
    out += _table(
        ["goal", "target", "measured", "met"],
        [[g["name"], g["target"], g["measured"], g["met"]] for g in results["goals"]],
    )
    if "env" in s and not _skipped("env", s["env"]):
        env = s["env"]
        out += ['## Env throughput (`gymnasium.make("StarRisUvaa-v0")`, wrappers included)', ""]
        rows = [
            [
                name,
                r["steps_per_s"]["median"],
                r["steps_per_s"]["max"],
                r["us_per_step"],
                r["steps"],
                len(r["steps_per_s"]["repeats"]),
            ]
            for name, r in env.items()
            if isinstance(r, dict) and "steps_per_s" in r
        ]
        out += _table(
            ["case", "steps/s (median)", "steps/s (best)", "us/step (median)", "steps per repeat", "repeats"], rows
        )
        out += [
            f"Cases timed round robin; load after: {env['load_after']}. Fast path / reference path (atso): "
            f"{_f(env['fast_over_reference'])}x. Step cost, exact / far-field array model (atso): "
            f"{_f(env.get('exact_over_far_field'))}x. Step cost with / without the difference rewards (atso): "
            f"{_f(env.get('difference_over_plain'))}x. Step cost in / without the residual frame on best_scripted "
            f"(atso): {_f(env.get('residual_over_plain'))}x.",
            "",
        ]
    if "breakdown" in s and not _skipped("breakdown", s["breakdown"]):
        b = s["breakdown"]
        out += ["## Where an env step's time goes (atso, fast path)", ""]
        out += _table(
            ["part", "us (median)", "us (best)"],
            [[name, value, b["us_min"][name]] for name, value in b["us_median"].items()],
        )
        out += [f"{b['note']}.", ""]
    if "atso" in s and not _skipped("atso", s["atso"]):
        a = s["atso"]
        out += [
            f"## ATSO per slot ({a['n_elements']} elements x {a['candidates_per_element']} candidates, "
            f"{a['objective']}, real slots)",
            "",
        ]
        out += _table(
            ["implementation", "us/slot (median)", "us/slot (best)", "slots"],
            [
                ["numba kernel", a["kernel"]["us_per_slot"], a["kernel"]["us_min"], a["kernel"]["slots"]],
                ["numpy reference", a["reference"]["us_per_slot"], a["reference"]["us_min"], a["reference"]["slots"]],
            ],
        )
        g = a["agreement"]
        out += [
            f"Kernel speed-up {_f(a['speedup'])}x; same choices on {g['same_choices']}/{g['slots']} slots, "
            f"objectives within {_f(g['objective_max_rel_diff'])} relative.",
            "",
        ]
    if "naive" in s and not _skipped("naive", s["naive"]):
        n = s["naive"]
        out += ["## Naive step (benchmarks/naive_step.py: quadrature, Python loops)", ""]
        rows = [
            [name, c["rate_env_bps"], c["rate_naive_bps"], c["rate_rel_diff"], c["integral_quadrature_rel_diff"]]
            for name, c in n["checks"].items()
        ]
        out += [
            f"Naive {_f(n['naive_us_per_step'] / 1e3)} ms/step against the env's "
            f"{_f(n['env_us_per_step'])} us/step (atso, fast path): **{_f(n['speedup_vs_naive'])}x**.",
            "",
        ]
        out += _table(
            [
                "check state",
                "env rate (bit/s)",
                "naive rate (bit/s)",
                "rate rel. diff",
                "integral rel. diff (quadrature)",
            ],
            rows,
        )
        out += [f"Check passed: {_f(n['check_passed'])} ({n['check_tolerance']}).", ""]
    for key, title in (
        ("learner", "Learner gradient step"),
        ("flops", "FLOPs of one gradient step"),
        ("learner_shipped", "Learner gradient step at the shipped hidden size"),
        ("training", "Training slots at the shipped configurations"),
        ("learner_scaling", "Learner step over N_M"),
        ("scaling", "Env step scaling"),
        ("memory", "Memory of a short training run"),
        ("parallel", "Parallel data collection"),
    ):
        if key in s:
            out += [f"## {title}", ""] + (_skipped(key, s[key]) or _section(key, s[key]))
    return "\n".join(out).rstrip() + "\n"


def _section(key: str, sec: dict[str, Any]) -> list[str]:
    if key == "training":
        rows = [
            [name, str(r["net_arch"]), r["slots_per_s"], r["slots_per_cpu_s"], r.get("x_sac_rate")]
            for name, r in sec["learners"].items()
        ]
        lines = [
            f"Default scenario, zoo configuration of each learner (SAC: HMCD's without the multi-agent keys), torch "
            f"threads {sec['torch_threads']}, median of {sec['rounds']} interleaved rounds x "
            f"{sec['slots_per_round']} slots (env step, rollout hooks, one gradient step each).",
            "",
            *_table(["learner", "net_arch", "slots/s", "slots per CPU-s", "rate / SAC's (median of rounds)"], rows),
        ]
        return [*lines, f"Errors: {sec['errors']}", ""] if sec["errors"] else lines
    if key in ("learner", "learner_shipped"):
        if sec.get("format") == "text":
            return ["```", sec["output"].rstrip(), "```", ""]
        rows = [[name, r["ms_per_step"], r.get("x_sac")] for name, r in sec["learners"].items()]
        lines = [
            f"N = {sec['n_agents']}, hidden {sec['hidden']}, batch {sec['batch']}, torch threads "
            f"{sec['torch_threads']}, median of {sec['rounds']} interleaved rounds x {sec['steps_per_timing']} "
            "steps.",
            "",
            *_table(["learner", "ms/step", "x SAC (median of rounds)"], rows),
        ]
        return [*lines, f"Errors: {sec['errors']}", ""] if sec["errors"] else lines
    if key == "flops":
        rows = [
            [name, sec[name]["flops_per_step"] / 1e9, sec[name]["gflops_achieved"], sec[name]["fraction_of_matmul"]]
            for name in ("HMCD", "SAC")
            if name in sec
        ]
        return [
            f"fp32 1024 x 1024 matmul: {_f(sec['matmul_gflops'])} GFLOP/s on this machine.",
            "",
            *_table(["learner", "GFLOP per step", "GFLOP/s achieved", "fraction of matmul"], rows),
        ]
    if key == "learner_scaling":
        rows = [
            [
                p["n_agents"],
                p.get("SAC", {}).get("ms_per_step"),
                p.get("HMCD", {}).get("ms_per_step"),
                p.get("HMCD", {}).get("x_sac"),
            ]
            for p in sec["points"]
        ]
        return _table(["N_M", "SAC ms/step", "HMCD ms/step", "HMCD x SAC"], rows)
    if key == "scaling":
        uavs = sorted({p["n_uavs"] for p in sec["points"]})
        elements = sorted({p["n_elements"] for p in sec["points"]})
        lines = []
        for key_name, label in (("us_per_step", "median"), ("us_per_step_best", "best round")):
            lookup = {(p["n_uavs"], p["n_elements"]): p[key_name] for p in sec["points"]}
            rows = [[n, *[lookup.get((n, e)) for e in elements]] for n in uavs]
            lines += [f"Env step (us, fast path, atso, {label}) over N_M (rows) and N_S (columns):", ""]
            lines += _table(["N_M \\ N_S", *map(str, elements)], rows)
        if sec.get("candidates"):
            lines += _table(
                [
                    "ATSO phase candidates (N_S = 256)",
                    "candidates per element",
                    "us/step (median)",
                    "us/step (best round)",
                ],
                [
                    [p["phase_candidates"], p["candidates_per_element"], p["us_per_step"], p["us_per_step_best"]]
                    for p in sec["candidates"]
                ],
            )
        exps = [f"N_M {_f(sec['exponent_n_uavs'])}", f"N_S {_f(sec['exponent_n_elements'])}"]
        if "exponent_candidates" in sec:
            exps.append(f"candidates {_f(sec['exponent_candidates'])}")
        return [*lines, f"Marginal cost exponents ({sec['note']}): {', '.join(exps)}.", ""]
    if key == "memory":
        mib = 2.0**20
        return [
            f"{sec['algorithm']}, {sec['timesteps']} env steps ({sec['gradient_steps']} gradient steps), "
            f"buffer {sec['buffer_size']:,} transitions, hidden {sec['hidden']}, batch {sec['batch_size']}.",
            "",
            *_table(
                ["quantity", "MiB"],
                [
                    ["max RSS after imports", sec["max_rss_after_imports_bytes"] / mib],
                    ["max RSS after building the learner", sec["max_rss_after_build_bytes"] / mib],
                    ["max RSS after learn (peak)", sec["max_rss_peak_bytes"] / mib],
                    ["replay buffer arrays (allocated)", sec["buffer_bytes"] / mib],
                    [f"formula {sec['formula']}", sec["buffer_formula_bytes"] / mib],
                ],
            ),
            "The buffer's `np.zeros` pages become resident only as transitions are written.",
            "",
        ]
    if key == "parallel":
        rows = [[r["vec_env"], r["n_envs"], r["transitions_per_s"], r["startup_s"]] for r in sec["runs"]]
        return [
            *_table(["VecEnv", "envs", "transitions/s (median)", "start-up s"], rows),
            f"Best SubprocVecEnv / best DummyVecEnv: {_f(sec['subproc_over_dummy'])}. {sec['note']}",
            "",
        ]
    return ["```", str(sec), "```", ""]
