"""A naive reference slot, written from the paper's formulas as they stand, to measure the speed-up.

This is what a direct transcription of Sec. III-IV and Algorithm 1 costs, with the conventions of
docs/modelling.md (steering toward the STAR-RIS, UPA phase convention, Gauss-Markov users, eq. 21
normalisation) so that it computes the same slot as the env:

- the denominator of eqs. 11-12, ``int_0^2pi int_0^pi |AF|^2 sin th dth dph``, by quadrature
  (Gauss-Legendre in ``cos th`` x trapezoid in ``ph``, 181 x 360 points by default), the array factor
  (eq. 3) accumulated on the grid by a Python loop over the UAVs;
- the UPA responses (eqs. 5, 9), the channels (eqs. 4, 6-8, 10) and the received signals with Python
  loops over the elements; the UAV motion, energy (eqs. 14-15), collisions and rewards (eq. 21) with
  Python loops over the UAVs;
- ATSO (Algorithm 1) with Python loops over the elements and over every candidate.

It draws its random numbers from a generator in the env's order (Gauss-Markov normals, fading
normals, ATSO uniforms), so from a copy of the env's generator it reproduces the env's slot;
:func:`check_against_env` measures how closely. The quadrature is exact only once the grid resolves
the swarm's aperture (``k D`` radians): for a swarm spread over 100 m at 2.4 GHz (``k D ~ 5000``)
181 x 360 points alias, and the rate differs accordingly; the check reports both cases.
"""

from __future__ import annotations

import cmath
import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

SPEED_OF_LIGHT = 299_792_458.0
GRAVITY = 9.81


@dataclass
class NaiveState:
    """The env state a slot starts from, as plain Python lists.

    :param positions: UAV positions, ``N`` lists of 3 (m).
    :param previous_speed: previous 3D speeds, ``N`` (m/s).
    :param users: per user ``[x, y, speed, direction, mean direction]`` (m, m/s, rad), K then J.
    :param split: ATSO warm start ``a^R_s``; ``phase_r``, ``phase_t``: phases (rad), ``N_S`` each.
    :param direct_phase: phases of the previous slot's direct channels (rad), or ``None``.
    :param slot: slots elapsed in the episode.
    """

    positions: list[list[float]]
    previous_speed: list[float]
    users: list[list[float]]
    split: list[float]
    phase_r: list[float]
    phase_t: list[float]
    direct_phase: list[float] | None
    slot: int


def state_from_env(env: Any) -> NaiveState:
    """Read the state of a ``StarRisUvaa-v0`` env (ATSO controller) before its next step."""
    sim = env.unwrapped._simulator
    users = sim.users
    controller = sim.controller
    split, phase_r, phase_t = (list(map(float, a)) for a in controller._state)
    direct = controller._direct_phase
    return NaiveState(
        positions=[list(map(float, p)) for p in sim.positions],
        previous_speed=list(map(float, sim.previous_speed)),
        users=[
            [
                float(users.positions[u, 0]),
                float(users.positions[u, 1]),
                float(users.speeds[u]),
                float(users.directions[u]),
                float(users.mean_directions[u]),
            ]
            for u in range(2)
        ],
        split=split,
        phase_r=phase_r,
        phase_t=phase_t,
        direct_phase=None if direct is None else list(map(float, direct)),
        slot=int(sim.slot),
    )


def _power(v: float, c: Any) -> float:
    """Rotary-wing propulsion power P(v) of eq. 14 (Zeng et al. 2019) (W)."""
    blade = (
        c.profile_drag_coefficient
        / 8
        * c.air_density_kg_m3
        * c.rotor_solidity
        * c.rotor_disc_area_m2
        * c.blade_angular_velocity_rad_s**3
        * c.rotor_radius_m**3
    )
    induced = (
        (1 + c.induced_power_correction)
        * c.aircraft_weight_n**1.5
        / math.sqrt(2 * c.air_density_kg_m3 * c.rotor_disc_area_m2)
    )
    v0 = c.rotor_induced_velocity_mps
    return (
        blade * (1 + 3 * v * v / c.rotor_tip_speed_mps**2)
        + induced * math.sqrt(math.sqrt(1 + v**4 / (4 * v0**4)) - v * v / (2 * v0 * v0))
        + 0.5 * c.fuselage_drag_ratio * c.air_density_kg_m3 * c.rotor_solidity * c.rotor_disc_area_m2 * v**3
    )


def _unit_and_distance(a: list[float], b: list[float]) -> tuple[list[float], float]:
    d = [b[i] - a[i] for i in range(3)]
    r = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    return ([x / r for x in d] if r > 0 else [0.0, 0.0, 0.0]), r


def quadrature_integral(
    excitations: list[complex], rel: list[list[float]], k: float, n_theta: int, n_phi: int
) -> float:
    """``int int |AF|^2 sin th dth dph`` (eqs. 11-12, ``w = 1``) on a Gauss-Legendre x trapezoid grid."""
    nodes, weights = np.polynomial.legendre.leggauss(n_theta)  # in cos(theta): d cos = sin th d th
    sin_t = np.sqrt(1.0 - nodes**2)[:, None]
    phi = np.arange(n_phi)[None, :] * (2 * math.pi / n_phi)
    ux, uy, uz = sin_t * np.cos(phi), sin_t * np.sin(phi), nodes[:, None] * np.ones_like(phi)
    af = np.zeros((n_theta, n_phi), dtype=complex)
    for m, c in enumerate(excitations):  # eq. 3, one UAV at a time
        af += c * np.exp(1j * k * (rel[m][0] * ux + rel[m][1] * uy + rel[m][2] * uz))
    return float(np.sum(weights[:, None] * np.abs(af) ** 2) * (2 * math.pi / n_phi))


def _atso(
    cfg: Any,
    state: NaiveState,
    ck: list[complex],
    cj: list[complex],
    hk: complex,
    hj: complex,
    snr: float,
    uniforms: np.ndarray,
) -> tuple[list[float], list[float], list[float]]:
    """Algorithm 1, candidate by candidate (the same adaptive sets and tempered draw as the env)."""
    n_a, n_p = cfg.atso_amplitude_candidates, cfg.atso_phase_candidates
    a_off = [cfg.atso_amplitude_spread * (-1 + 2 * i / (n_a - 1)) if n_a > 1 else 0.0 for i in range(n_a)]
    p_off = [cfg.atso_phase_spread_rad * 2 * (i - n_p // 2) / n_p for i in range(n_p)]  # distinct on the circle
    split, pr, pt = list(state.split), list(state.phase_r), list(state.phase_t)
    if state.direct_phase is not None:  # warm start in the direct paths' phase frame
        rot = (cmath.phase(hk) - state.direct_phase[0], cmath.phase(hj) - state.direct_phase[1])
        pr = [(p + rot[0]) % (2 * math.pi) for p in pr]
        pt = [(p + rot[1]) % (2 * math.pi) for p in pt]
    power = cfg.atso_objective == "paper_power"

    def metric(zk: complex, zj: complex) -> float:
        if power:
            return snr * abs(zk + zj) ** 2
        return cfg.bandwidth_hz * (math.log2(1 + snr * abs(zk) ** 2) + math.log2(1 + snr * abs(zj) ** 2))

    sk, sj = hk, hj
    for s in range(len(ck)):
        sk += math.sqrt(split[s]) * cmath.exp(1j * pr[s]) * ck[s]
        sj += math.sqrt(1 - split[s]) * cmath.exp(1j * pt[s]) * cj[s]
    best, best_step, old = metric(sk, sj), -1, (list(split), list(pr), list(pt))
    temp = cfg.atso_t_init
    for s in range(len(ck)):
        base_k = sk - math.sqrt(split[s]) * cmath.exp(1j * pr[s]) * ck[s]
        base_j = sj - math.sqrt(1 - split[s]) * cmath.exp(1j * pt[s]) * cj[s]
        cands, metrics = [], []
        for da in a_off:
            a = min(max(split[s] + temp * da, 0.0), 1.0)
            for dr in p_off:
                for dt in p_off:
                    zk = base_k + math.sqrt(a) * cmath.exp(1j * (pr[s] + temp * dr)) * ck[s]
                    zj = base_j + math.sqrt(1 - a) * cmath.exp(1j * (pt[s] + temp * dt)) * cj[s]
                    cands.append((a, pr[s] + temp * dr, pt[s] + temp * dt, zk, zj))
                    metrics.append(metric(zk, zj))
        top, bottom = max(metrics), min(metrics)
        choice = metrics.index(top)
        if temp > cfg.atso_t_min and top > bottom:
            scale = cfg.atso_selection_scale * temp * (top - bottom)
            weights = [math.exp((m - top) / scale) for m in metrics]
            target, running = uniforms[s] * sum(weights), 0.0
            for c, w in enumerate(weights):
                running += w
                if running >= target:
                    choice = c
                    break
        a, tr, tt, sk, sj = cands[choice]
        split[s], pr[s], pt[s] = a, tr % (2 * math.pi), tt % (2 * math.pi)
        if metrics[choice] > best:
            best, best_step = metrics[choice], s
        temp = max(cfg.atso_cooling * temp, cfg.atso_t_min)
    for s in range(best_step + 1, len(ck)):
        split[s], pr[s], pt[s] = old[0][s], old[1][s], old[2][s]
    return split, pr, pt


def naive_slot(
    cfg: Any,
    state: NaiveState,
    joint_action: np.ndarray,
    rng: np.random.Generator,
    n_theta: int = 181,
    n_phi: int = 360,
) -> dict[str, Any]:
    """One slot from ``state`` under the joint ``[-1, 1]`` action ``(4 N,)``; draws from ``rng``.

    :param cfg: the ``ScenarioConfig`` (read field by field; ``ris_controller`` must be ``"atso"``).
    :return: rates (bit/s), energy (J), per-UAV rewards, the quadrature integral and the UAVs'
        excitations and relative positions (for comparing the integral with its closed form).
    """
    n, dt, mass = cfg.n_uavs, cfg.slot_s, cfg.uav_mass_kg
    lam = SPEED_OF_LIGHT / cfg.carrier_hz
    k, rho = 2 * math.pi / lam, (lam / (4 * math.pi)) ** 2
    noise = 10 ** ((cfg.noise_psd_dbm_per_hz + 10 * math.log10(cfg.bandwidth_hz) - 30) / 10)
    low = [cfg.uav_area_x_m[0], cfg.uav_area_y_m[0], cfg.uav_altitude_m[0]]
    high = [cfg.uav_area_x_m[1], cfg.uav_area_y_m[1], cfg.uav_altitude_m[1]]
    a_low = [0.0, cfg.min_horizontal_speed_mps, -math.pi, -cfg.max_vertical_speed_mps]
    a_high = [1.0, cfg.max_horizontal_speed_mps, math.pi, cfg.max_vertical_speed_mps]
    # UAV actions (eq. 19), motion, energy (eqs. 14-15), constraints 17c-17f.
    pos, moved, energy, oob, currents, speed3 = [], [], [], [], [], []
    for m in range(n):
        act = []
        for i in range(4):
            x = min(max(float(joint_action[4 * m + i]), -1.0), 1.0)
            act.append(min(max(a_low[i] + (x + 1) * 0.5 * (a_high[i] - a_low[i]), a_low[i]), a_high[i]))
        currents.append(act[0])
        step = [act[1] * math.cos(act[2]), act[1] * math.sin(act[2]), act[3]]
        intended = [state.positions[m][i] + dt * step[i] for i in range(3)]
        oob.append(any(intended[i] < low[i] or intended[i] > high[i] for i in range(3)))
        p = [min(max(intended[i], low[i]), high[i]) for i in range(3)]
        d = [p[i] - state.positions[m][i] for i in range(3)]
        v_h, v3 = math.hypot(d[0], d[1]) / dt, math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2) / dt
        energy.append(
            _power(v_h, cfg) * dt + 0.5 * mass * (v3**2 - state.previous_speed[m] ** 2) + mass * GRAVITY * d[2]
        )
        pos.append(p)
        moved.append(d)
        speed3.append(v3)
    collisions = [
        sum(1 for q in range(n) if q != m and math.dist(pos[m], pos[q]) < cfg.min_separation_m) for m in range(n)
    ]
    # Gauss-Markov users (docs/modelling.md sec. 5).
    g = rng.standard_normal((2, 2)) * math.sqrt(1 - cfg.user_memory**2)
    regions = [(cfg.user_k_area_x_m, cfg.user_k_area_y_m), (cfg.user_j_area_x_m, cfg.user_j_area_y_m)]
    users = []
    for u, user in enumerate(state.users):
        x, y, s, heading, dm = user
        xy, mirror = [x + s * dt * math.cos(heading), y + s * dt * math.sin(heading)], [False, False]
        for i, (lo, hi) in enumerate(regions[u]):
            if xy[i] < lo or xy[i] > hi:
                xy[i], mirror[i] = min(max(2 * lo - xy[i] if xy[i] < lo else 2 * hi - xy[i], lo), hi), True
        a = cfg.user_memory
        s_new = max(a * s + (1 - a) * cfg.user_mean_speed_mps + cfg.user_speed_std_mps * g[0][u], 0.0)
        d_new = a * heading + (1 - a) * dm + cfg.user_direction_std_rad * g[1][u]
        if mirror[0]:
            d_new, dm = math.pi - d_new, math.pi - dm
        if mirror[1]:
            d_new, dm = -d_new, -dm
        users.append([xy[0], xy[1], s_new, d_new, dm])
    # UVAA (eq. 3) with steering toward the RIS, and the normalising integral by quadrature.
    ris = list(cfg.ris_center_m)
    centre = [sum(p[i] for p in pos) / n for i in range(3)]
    rel = [[p[i] - centre[i] for i in range(3)] for p in pos]
    targets = [ris, [users[0][0], users[0][1], 0.0], [users[1][0], users[1][1], 0.0]]
    from_uvaa = [_unit_and_distance(centre, t) for t in targets]
    from_ris = [_unit_and_distance(ris, t) for t in [centre, *targets[1:]]]
    exc = []
    for m in range(n):
        psi = -k * sum(rel[m][i] * from_uvaa[0][0][i] for i in range(3)) if cfg.steering == "ris" else 0.0
        exc.append(currents[m] * cmath.exp(1j * psi))
    af = [
        sum(exc[m] * cmath.exp(1j * k * sum(u[i] * rel[m][i] for i in range(3))) for m in range(n))
        for u, _ in from_uvaa
    ]
    integral = quadrature_integral(exc, rel, k, n_theta, n_phi)
    # STAR-RIS UPA responses (eqs. 5, 9): rows along z, columns along x, element (r, q) phase -k d . u.
    spacing, rows, cols = cfg.ris_spacing_wavelengths * lam, cfg.ris_rows, cfg.ris_cols
    resp = [
        [cmath.exp(-1j * k * spacing * (r * u[2] + q * u[0])) for r in range(rows) for q in range(cols)]
        for u, _ in from_ris
    ]
    n_s = rows * cols
    f = rng.standard_normal((2 + 2 * n_s, 2))
    fade = [complex(f[i][0], f[i][1]) * math.sqrt(0.5) for i in range(2 + 2 * n_s)]
    beta, block = cfg.rician_factor, 10 ** (-cfg.direct_blockage_db / 20)
    h_ms = [
        af[0] * math.sqrt(rho * from_uvaa[0][1] ** -cfg.path_loss_exponent_uav_ris) * resp[0][s] for s in range(n_s)
    ]  # eq. 4
    direct = [
        af[1 + u] * math.sqrt(rho * from_uvaa[1 + u][1] ** -cfg.path_loss_exponent_direct) * fade[u] * block
        for u in range(2)
    ]  # eqs. 6-7
    cascade = []
    for u in range(2):  # eqs. 8, 10, then h_MS,s h_SU,s
        amp = math.sqrt(rho * from_ris[1 + u][1] ** -cfg.path_loss_exponent_ris_user)
        cascade.append(
            [
                h_ms[s]
                * amp
                * (math.sqrt(beta / (1 + beta)) * resp[1 + u][s] + math.sqrt(1 / (1 + beta)) * fade[2 + u * n_s + s])
                for s in range(n_s)
            ]
        )
    snr = cfg.transmit_power_w / noise * 4 * math.pi * cfg.array_efficiency / integral if integral > 0 else 0.0
    split, pr, pt = _atso(cfg, state, cascade[0], cascade[1], direct[0], direct[1], snr, rng.random(n_s))
    # Gains (eqs. 11-12) and rates (eq. 13).
    rates = []
    for u, (amps, phases) in enumerate(((split, pr), (split, pt))):
        h = direct[u] + sum(
            math.sqrt(amps[s] if u == 0 else 1 - amps[s]) * cmath.exp(1j * phases[s]) * cascade[u][s]
            for s in range(n_s)
        )
        gain = 4 * math.pi * abs(h) ** 2 * cfg.array_efficiency / integral if integral > 0 else 0.0
        rates.append(cfg.bandwidth_hz * math.log2(1 + cfg.transmit_power_w * gain / noise))
    # Rewards (eq. 21, normalised as in star_ris_uvaa.reward).
    rate = rates[0] + rates[1]
    e0 = cfg.energy_scale_j or _power(0.0, cfg) * dt
    ref = list(cfg.reference_point_m or [(lo + hi) / 2 for lo, hi in zip(low, high)])
    half_diag = 0.5 * math.dist(low, high)
    eps = cfg.penalty_epsilon + (1 - cfg.penalty_epsilon) * min(
        state.slot / max(cfg.penalty_ramp_slots or cfg.horizon, 1), 1.0
    )
    rewards = []
    for m in range(n):
        if oob[m] or collisions[m]:
            rewards.append(-(eps * oob[m] + eps * collisions[m]))
            continue
        to_ris = [ris[i] - pos[m][i] for i in range(3)]
        norm = math.hypot(*to_ris) * math.hypot(*moved[m])
        cosine = sum(to_ris[i] * moved[m][i] for i in range(3)) / norm if norm > 0 else 0.0
        rewards.append(
            cfg.rate_weight * rate / cfg.rate_scale_bps
            - cfg.energy_weight * energy[m] / e0
            + cfg.proximity_weight * cosine
            - cfg.boundary_weight * math.dist(ref, pos[m]) / half_diag
        )
    return {
        "rate_bps": rate,
        "rate_k_bps": rates[0],
        "rate_j_bps": rates[1],
        "energy_j": energy,
        "agent_rewards": rewards,
        "integral": integral,
        "excitations": exc,
        "relative_positions": rel,
        "uav_positions": pos,
        "speeds": speed3,
    }


def check_against_env(
    overrides: dict[str, Any], seed: int = 0, warm_steps: int = 3, n_theta: int = 181, n_phi: int = 360
) -> dict[str, Any]:
    """Run one env slot and the naive slot from the same state and generator; their differences.

    :return: relative differences of the rate and the integral (naive quadrature against the closed
        form), and the largest relative difference of the energies and absolute of the rewards.
    """
    import gymnasium

    import star_ris_uvaa
    from star_ris_uvaa.physics.array import normalising_integral_closed_form

    # The naive slot reads the joint action as eq. 19 writes it: (I, speed, heading, vertical speed).
    env = gymnasium.make(star_ris_uvaa.ENV_ID, **{"horizontal_action": "polar", **overrides})
    env.reset(seed=seed)
    action = np.random.default_rng(seed).uniform(-1.0, 1.0, env.action_space.shape)
    for _ in range(warm_steps):
        env.step(action * 0.3)
    state = state_from_env(env)
    rng = copy.deepcopy(env.unwrapped._simulator.rng)  # type: ignore[attr-defined]
    info = env.step(action)[4]
    cfg = env.unwrapped.config  # type: ignore[attr-defined]
    naive = naive_slot(cfg, state, action, rng, n_theta=n_theta, n_phi=n_phi)
    closed = normalising_integral_closed_form(
        np.array(naive["excitations"]),
        np.array(naive["relative_positions"]),
        2 * math.pi * cfg.carrier_hz / SPEED_OF_LIGHT,
    )
    return {
        "config": overrides,
        "rate_env_bps": info["rate_bps"],
        "rate_naive_bps": naive["rate_bps"],
        "rate_rel_diff": abs(naive["rate_bps"] - info["rate_bps"]) / info["rate_bps"],
        "integral_quadrature_rel_diff": abs(naive["integral"] - closed) / closed,
        "energy_max_rel_diff": float(
            np.max(np.abs(np.array(naive["energy_j"]) - info["energy_j"]) / np.abs(info["energy_j"]))
        ),
        "reward_max_abs_diff": float(np.max(np.abs(np.array(naive["agent_rewards"]) - info["agent_rewards"]))),
        "grid": [n_theta, n_phi],
    }
