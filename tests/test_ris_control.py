"""STAR-RIS controllers: ATSO (Algorithm 1), the co-phased optimum, random and fixed coefficients.

The ATSO vs cophase vs random comparison on the default scenario prints its numbers (run with ``-s``):
``pytest tests/test_ris_control.py -k default_scenario -s``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import optimize

import star_ris_uvaa
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.ris_control import (
    PAPER_POWER,
    SUM_RATE,
    AtsoController,
    CophaseController,
    FixedController,
    RandomController,
    RisConfiguration,
    RisProblem,
    atso_sweep,
    atso_sweep_reference,
    cophase_configuration,
    make_controller,
    objective_value,
)

BANDWIDTH = 2e6
OBJECTIVES = (SUM_RATE, PAPER_POWER)


def random_problem(rng: np.random.Generator, n: int) -> RisProblem:
    """A synthetic slot: per-side cascade scales, a direct path from negligible to dominant, SNR 0.1..1e4."""
    cascade = (rng.normal(size=(2, n)) + 1j * rng.normal(size=(2, n))) * rng.uniform(0.05, 1.0, (2, 1))
    direct = (rng.normal(size=2) + 1j * rng.normal(size=2)) * rng.choice([1e-3, 0.3, 1.0, 3.0]) * np.sqrt(n)
    reference = np.abs(direct).sum() ** 2 + np.abs(cascade).sum() ** 2
    snr_scale = 10 ** rng.uniform(-1.0, 4.0) / reference
    return RisProblem(cascade, direct, float(snr_scale), BANDWIDTH)


def random_state(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    split = rng.uniform(0, 1, n)
    split[rng.random(n) < 0.1] = 0.0
    split[rng.random(n) < 0.1] = 1.0
    return split, rng.uniform(0, 2 * np.pi, n), rng.uniform(0, 2 * np.pi, n)


def config_objective(
    problem: RisProblem, split: np.ndarray, phase_r: np.ndarray, phase_t: np.ndarray, objective: str
) -> float:
    return objective_value(problem, RisConfiguration(split, phase_r, phase_t, 0.0).coefficients(), objective)


def sweep_arguments(
    problem: RisProblem,
    state: tuple[np.ndarray, np.ndarray, np.ndarray],
    uniforms: np.ndarray,
    t_init: float,
    cooling: float,
    t_min: float,
    scale: float,
    n_a: int,
    n_p: int,
    objective: str,
) -> tuple:  # type: ignore[type-arg]
    split, phase_r, phase_t = (np.array(x, dtype=float) for x in state)
    return (
        problem.cascade[0].copy(),
        problem.cascade[1].copy(),
        complex(problem.direct[0]),
        complex(problem.direct[1]),
        problem.snr_scale,
        problem.bandwidth_hz,
        split,
        phase_r,
        phase_t,
        uniforms,
        t_init,
        cooling,
        t_min,
        scale,
        0.5 * np.linspace(-1, 1, n_a),
        np.pi * np.linspace(-1, 1, n_p),
        objective == PAPER_POWER,
    )


class Recorder:
    """A controller that delegates to ``inner`` and records each slot's problem and configuration."""

    name = "recorder"

    def __init__(self, inner: object) -> None:
        self.inner = inner
        self.problems: list[RisProblem] = []
        self.configurations: list[RisConfiguration] = []

    def reset(self, n_elements: int, rng: np.random.Generator) -> None:
        self.inner.reset(n_elements, rng)  # type: ignore[attr-defined]

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        configuration = self.inner.configure(problem, rng)  # type: ignore[attr-defined]
        self.problems.append(problem)
        self.configurations.append(configuration)
        return configuration


def record_episode(seed: int, steps: int, **config: object) -> Recorder:
    """Run the centralised env with every UAV hovering at full excitation and record the STAR-RIS slots."""
    env = star_ris_uvaa.StarRisUvaaEnv(**config)
    simulator = env.parallel_env.simulator
    recorder = Recorder(simulator.controller)
    simulator.controller = recorder  # type: ignore[assignment]
    env.reset(seed=seed)
    action = np.tile([1.0, -1.0, 0.0, 0.0], env.n_agents)  # I = 1, v = 0, heading 0, no climb
    for _ in range(steps):
        env.step(action)
    return recorder


# --- objective and the analytic co-phased optimum ---


def test_objective_value_by_hand() -> None:
    cascade = np.array([[1 + 1j, 0.5 + 0j], [-1j, 2 + 0j]])
    direct = np.array([0.2 + 0j, -0.1j])
    problem = RisProblem(cascade, direct, 3.0, BANDWIDTH)
    coefficients = np.array([[0.6 * np.exp(0.2j), 0.8 + 0j], [0.8j, 0.6 + 0j]])
    y_k = (1 + 1j) * 0.6 * np.exp(0.2j) + 0.5 * 0.8 + 0.2
    y_j = -1j * 0.8j + 2 * 0.6 - 0.1j
    expected_rate = BANDWIDTH * (np.log2(1 + 3.0 * abs(y_k) ** 2) + np.log2(1 + 3.0 * abs(y_j) ** 2))
    assert objective_value(problem, coefficients, SUM_RATE) == pytest.approx(expected_rate, rel=1e-12)
    assert objective_value(problem, coefficients, PAPER_POWER) == pytest.approx(3.0 * abs(y_k + y_j) ** 2, rel=1e-12)
    with pytest.raises(ValueError, match="objective must be 'sum_rate' or 'paper_power'"):
        objective_value(problem, coefficients, "power")


def test_cophase_aligns_every_element_with_its_direct_path(rng: np.random.Generator) -> None:
    for _ in range(20):
        problem = random_problem(rng, 12)
        config = cophase_configuration(problem)
        coefficients = config.coefficients()
        for side in range(2):
            terms = coefficients[side] * problem.cascade[side]
            nonzero = np.abs(terms) > 1e-12 * np.abs(problem.cascade[side]).max()
            np.testing.assert_allclose(np.angle(terms[nonzero] * np.conj(problem.direct[side])), 0.0, atol=1e-9)
        # |h_eff,K| = |h_MK| + sum sqrt(a) |c_K| and likewise for J.
        received = np.einsum("us,us->u", problem.cascade, coefficients) + problem.direct
        split = config.reflection_split
        expected = np.abs(problem.direct) + np.array(
            [np.sqrt(split) @ np.abs(problem.cascade[0]), np.sqrt(1 - split) @ np.abs(problem.cascade[1])]
        )
        np.testing.assert_allclose(np.abs(received), expected, rtol=1e-9)
        assert config.objective == pytest.approx(objective_value(problem, coefficients), rel=1e-12)


def test_cophase_default_grid_is_close_to_a_fine_grid(rng: np.random.Generator) -> None:
    """The 257-point multiplier grid loses at most 1.5e-4 (relative) on 1000 random problems; asserted 5e-4."""
    for _ in range(30):
        problem = random_problem(rng, int(rng.integers(1, 40)))
        fine = cophase_configuration(problem, n_multipliers=20_001).objective
        assert fine * (1 - 5e-4) <= cophase_configuration(problem).objective <= fine * (1 + 1e-6)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_cophase_is_the_global_sum_rate_optimum_of_small_problems(rng: np.random.Generator, n: int) -> None:
    """Multi-start BFGS over all 3 N splits and phases never beats the co-phased configuration.

    Smooth parametrisation ``sqrt(a) = sin u``, ``sqrt(1 - a) = cos u`` (a sign is a phase of pi).
    """
    for _ in range(4):
        problem = random_problem(rng, n)
        best_known = cophase_configuration(problem, n_multipliers=20_001).objective
        cascade, direct, snr = problem.cascade, problem.direct, problem.snr_scale

        def negative_rate(
            x: np.ndarray, cascade: np.ndarray = cascade, direct: np.ndarray = direct, snr: float = snr
        ) -> float:
            u, phase_r, phase_t = x[:n], x[n : 2 * n], x[2 * n :]
            z_k = direct[0] + np.sum(np.sin(u) * np.exp(1j * phase_r) * cascade[0])
            z_j = direct[1] + np.sum(np.cos(u) * np.exp(1j * phase_t) * cascade[1])
            return -float(np.log2(1 + snr * abs(z_k) ** 2) + np.log2(1 + snr * abs(z_j) ** 2))

        found = (
            max(
                -optimize.minimize(negative_rate, rng.uniform(0, 2 * np.pi, 3 * n), method="BFGS").fun
                for _ in range(10)
            )
            * BANDWIDTH
        )
        assert found <= best_known * (1 + 1e-6)  # the 20001-point grid itself resolves the optimum to ~1e-8
        assert found >= best_known * (1 - 1e-3)  # the search is good enough for the bound to mean something


def test_random_and_fixed_controllers() -> None:
    rng = np.random.default_rng(3)
    problem = random_problem(rng, 2000)
    random_config = RandomController().configure(problem, rng)
    for values, high in (
        (random_config.reflection_split, 1.0),
        (random_config.reflection_phase, 2 * np.pi),
        (random_config.transmission_phase, 2 * np.pi),
    ):
        assert np.all((values >= 0) & (values < high))
        # Uniform on [0, high): mean high / 2 with SE high / sqrt(12 n).
        assert abs(values.mean() - high / 2) < 5 * high / np.sqrt(12 * values.size)
    assert random_config.objective == pytest.approx(objective_value(problem, random_config.coefficients()), rel=1e-12)
    fixed = FixedController().configure(problem, rng)
    np.testing.assert_array_equal(fixed.reflection_split, 0.5)
    np.testing.assert_array_equal(fixed.reflection_phase, 0.0)
    np.testing.assert_array_equal(fixed.transmission_phase, 0.0)
    fixed_power = FixedController(objective=PAPER_POWER).configure(problem, rng)
    assert fixed_power.objective == pytest.approx(objective_value(problem, fixed.coefficients(), PAPER_POWER))


def test_make_controller_and_bad_controller_arguments() -> None:
    config = ScenarioConfig(
        atso_t_init=2.0, atso_cooling=0.9, atso_t_min=0.2, atso_phase_candidates=7, atso_objective=PAPER_POWER
    )
    atso = make_controller(config)
    assert isinstance(atso, AtsoController)
    assert (atso.t_init, atso.cooling, atso.t_min, atso.objective) == (2.0, 0.9, 0.2, PAPER_POWER)
    assert atso.candidates_per_element == 3 * 7 * 7
    for name, cls in (("cophase", CophaseController), ("random", RandomController), ("fixed", FixedController)):
        controller = make_controller(config.replace(ris_controller=name))
        assert isinstance(controller, cls) and controller.name == name
    with pytest.raises(ValueError, match="objective must be"):
        AtsoController(objective="rate")
    with pytest.raises(ValueError, match="phase_candidates must be a positive odd integer"):
        AtsoController(phase_candidates=4)
    with pytest.raises(ValueError, match="amplitude_candidates must be a positive odd integer"):
        AtsoController(amplitude_candidates=0)
    with pytest.raises(ValueError, match="selection_scale must be > 0"):
        AtsoController(selection_scale=0.0)


# --- ATSO sweep ---


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_atso_sweep_compiled_matches_reference(rng: np.random.Generator, objective: str) -> None:
    for _ in range(40):
        n = int(rng.integers(1, 70))
        problem = random_problem(rng, n)
        state = random_state(rng, n)
        uniforms = rng.random(n)
        t_init = float(rng.choice([0.05, 0.5, 1.0, 3.0]))
        settings = (
            t_init,
            float(rng.uniform(0.5, 1.0)),
            float(rng.uniform(0, t_init)),
            float(rng.uniform(0.01, 1)),
            int(rng.choice([1, 3, 5])),
            int(rng.choice([1, 3, 5, 7])),
            objective,
        )
        compiled_args = sweep_arguments(problem, state, uniforms, *settings)
        reference_args = sweep_arguments(problem, state, uniforms, *settings)
        best_c, start_c = atso_sweep(*compiled_args)
        best_r, start_r = atso_sweep_reference(*reference_args)
        assert best_c == pytest.approx(best_r, rel=1e-9) and start_c == pytest.approx(start_r, rel=1e-9)
        np.testing.assert_allclose(compiled_args[6], reference_args[6], rtol=0, atol=1e-9)
        for index in (7, 8):  # phases, compared on the circle
            np.testing.assert_allclose(np.exp(1j * compiled_args[index]), np.exp(1j * reference_args[index]), atol=1e-9)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_atso_sweep_never_ends_below_its_start(rng: np.random.Generator, objective: str) -> None:
    for _ in range(200):
        n = int(rng.integers(1, 61))
        problem = random_problem(rng, n)
        state = random_state(rng, n)
        start_value = config_objective(problem, *state, objective)
        t_init = float(rng.choice([0.1, 1.0, 5.0]))
        args = sweep_arguments(problem, state, rng.random(n), t_init, 0.95, min(0.1, t_init), 0.05, 3, 5, objective)
        best, start = atso_sweep(*args)
        split, phase_r, phase_t = args[6], args[7], args[8]
        assert start == pytest.approx(start_value, rel=1e-9)
        assert best >= start
        # The returned arrays are the configuration whose objective is returned.
        assert config_objective(problem, split, phase_r, phase_t, objective) == pytest.approx(best, rel=1e-9)
        assert np.all((split >= 0) & (split <= 1))
        assert np.all((phase_r >= 0) & (phase_r < 2 * np.pi)) and np.all((phase_t >= 0) & (phase_t < 2 * np.pi))


def test_greedy_sweep_ignores_the_uniforms_and_improves_each_element(rng: np.random.Generator) -> None:
    """At T <= T_min the best candidate is taken; the current value is always a candidate."""
    problem = random_problem(rng, 20)
    state = random_state(rng, 20)
    results = []
    for _ in range(3):
        args = sweep_arguments(problem, state, rng.random(20), 0.3, 0.95, 0.3, 0.05, 3, 5, SUM_RATE)
        best, start = atso_sweep(*args)
        results.append((best, args[6].copy()))
        assert best >= start
    assert results[0][0] == results[1][0] == results[2][0]
    np.testing.assert_array_equal(results[0][1], results[1][1])


# --- ATSO controller ---


def test_atso_controller_is_reproducible_under_a_seed(rng: np.random.Generator) -> None:
    problems = [random_problem(rng, 30) for _ in range(10)]
    runs = []
    for seed in (11, 11, 12):
        controller = AtsoController()
        generator = np.random.default_rng(seed)
        controller.reset(30, generator)
        runs.append([controller.configure(problem, generator) for problem in problems])
    for first, second in zip(runs[0], runs[1]):
        np.testing.assert_array_equal(first.reflection_split, second.reflection_split)
        np.testing.assert_array_equal(first.reflection_phase, second.reflection_phase)
        np.testing.assert_array_equal(first.transmission_phase, second.transmission_phase)
        assert first.objective == second.objective
    assert any(not np.array_equal(a.reflection_phase, b.reflection_phase) for a, b in zip(runs[0], runs[2]))


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_atso_controller_compiled_and_reference_agree(rng: np.random.Generator, objective: str) -> None:
    problems = [random_problem(rng, 25) for _ in range(8)]
    outputs = []
    for compiled in (True, False):
        controller = AtsoController(objective=objective)
        configure = controller.kernel() if compiled else controller.configure
        generator = np.random.default_rng(5)
        outputs.append([configure(problem, generator) for problem in problems])
    for fast, slow in zip(*outputs):
        assert fast.objective == pytest.approx(slow.objective, rel=1e-9)
        np.testing.assert_allclose(fast.reflection_split, slow.reflection_split, atol=1e-9)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_atso_controller_improves_monotonically_on_a_fixed_problem(rng: np.random.Generator, objective: str) -> None:
    """Warm-started from its own previous output (no change in the direct phases), the objective never drops."""
    for _ in range(5):
        problem = random_problem(rng, 40)
        controller = AtsoController(objective=objective)
        controller.reset(40, rng)
        values = []
        for _ in range(15):
            config = controller.configure(problem, rng)
            assert config.objective == pytest.approx(
                objective_value(problem, config.coefficients(), objective), rel=1e-9
            )
            values.append(config.objective)
        assert np.all(np.diff(values) >= -1e-9 * abs(values[-1]))
        if objective == SUM_RATE:
            assert values[-1] <= cophase_configuration(problem, n_multipliers=20_001).objective * (1 + 1e-9)


def test_atso_against_cophase_and_random_on_the_default_scenario() -> None:
    """Default scenario (8 UAVs hovering, 60 elements), 100 slots, 3 seeds: the three controllers on the very
    same slot problems. ATSO must close more than half of the random-to-cophase gap; cophase bounds both."""
    atso_rates, cophase_rates, random_rates = [], [], []
    side = np.random.default_rng(0)
    for seed in range(3):
        recorder = record_episode(seed, 100)
        for problem, config in zip(recorder.problems, recorder.configurations):
            optimum = cophase_configuration(problem, n_multipliers=4097).objective
            random_value = RandomController().configure(problem, side).objective
            assert config.objective == pytest.approx(objective_value(problem, config.coefficients()), rel=1e-9)
            assert config.objective <= optimum * (1 + 1e-9)
            assert random_value <= optimum * (1 + 1e-9)
            atso_rates.append(config.objective)
            cophase_rates.append(cophase_configuration(problem).objective)
            random_rates.append(random_value)
    atso, cophase, random_mean = np.mean(atso_rates), np.mean(cophase_rates), np.mean(random_rates)
    gap_closed = (atso - random_mean) / (cophase - random_mean)
    print(
        f"\nATSO vs cophase vs random, default scenario, 3 x 100 slots: ATSO {atso / 1e6:.3f}, cophase "
        f"{cophase / 1e6:.3f}, random {random_mean / 1e6:.3f} Mbit/s; ATSO = {100 * atso / cophase:.1f}% of cophase "
        f"(gap {100 * (1 - atso / cophase):.1f}%), closes {100 * gap_closed:.0f}% of the random-cophase gap"
    )
    assert atso > random_mean + 0.5 * (cophase - random_mean)
    assert atso <= cophase


def test_paper_power_atso_in_the_env_reports_its_own_objective() -> None:
    recorder = record_episode(1, 10, atso_objective=PAPER_POWER, n_uavs=4)
    for problem, config in zip(recorder.problems, recorder.configurations):
        assert config.objective == pytest.approx(objective_value(problem, config.coefficients(), PAPER_POWER), rel=1e-9)


@pytest.mark.parametrize("controller", ["atso", "cophase", "random", "fixed"])
def test_energy_split_is_conserved_for_every_element_in_every_slot(controller: str) -> None:
    """a_R + a_T = 1 (constraint 17k), a in [0, 1] and phases in [0, 2 pi), every element, every slot."""
    recorder = record_episode(2, 30, ris_controller=controller, n_uavs=3)
    assert len(recorder.configurations) == 30
    for config in recorder.configurations:
        coefficients = config.coefficients()
        np.testing.assert_allclose(np.abs(coefficients[0]) ** 2 + np.abs(coefficients[1]) ** 2, 1.0, rtol=1e-12)
        assert np.all((config.reflection_split >= 0) & (config.reflection_split <= 1))
        for phase in (config.reflection_phase, config.transmission_phase):
            assert np.all((phase >= 0) & (phase < 2 * np.pi))
