"""Layouts shared by the fast path's kernels (:mod:`.fast_slot`) and the code that calls them.

The scenario's constants travel to the kernels as one float vector (:attr:`FastSlot.params`, indices
``P_*``); each slot's per-UAV results come back as rows of one float block (``ROW_*``), and the users'
state as one vector (``U_*``). :class:`FastSlot` packs a :class:`~.scenario.Scenario` once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .physics.constants import GRAVITY_MPS2
from .scenario import RIS_COL_AXIS, RIS_ROW_AXIS, Scenario

# --- layout of the constant parameter vector (see FastSlot.params) ---
P_DT, P_K, P_RHO, P_EXP_MS, P_EXP_SU, P_EXP_D, P_BLOCKAGE, P_LOS_W, P_NLOS_W, P_SNR_NUM = range(10)
P_SPACING, P_MIN_SEP, P_GM_A, P_GM_MEAN, P_GM_SPEED_STD, P_GM_DIR_STD, P_GM_NOISE = range(10, 17)
P_BLADE, P_INDUCED, P_TIP_SQ, P_V0_4, P_V0_2, P_PARASITE, P_HALF_MASS, P_MG = range(17, 25)
P_RATE_W, P_RATE_SCALE, P_ENERGY_W, P_ENERGY_SCALE, P_PROX_W, P_BOUND_W, P_HALF_DIAG = range(25, 32)
P_GAIN_NUM, P_PT, P_NOISE, P_BANDWIDTH, P_QOS_K, P_QOS_J = range(32, 38)
P_AREA_LO, P_AREA_HI, P_RIS_C, P_REF, P_ROW_AX, P_COL_AX = 38, 41, 44, 47, 50, 53  # 3 entries each
P_ACT_LO, P_ACT_HI = 56, 60  # 4 entries each
P_PENALTY_ADDS = 64  # 1.0: eq. 21's penalties are added to the first case (infeasible_reward='add')
N_PARAMS = 65

# --- rows of the per-UAV float block returned by slot_before_ris, shape (N_ROWS, N) ---
ROW_TERMS = 0  # rows 0-5: the reward terms in reward.TERM_NAMES order
ROW_TOTAL = 6  # eq. 21 per-UAV reward
ROW_ENERGY = 7  # E_m of the slot (J)
ROW_SPEED = 8  # 3D speed of the slot (m/s), the next slot's previous speed
ROW_EARNS = 9  # 1.0 where the UAV earns eq. 21's first case (feasible, or infeasible_reward='add')
N_ROWS = 10

# --- layout of the users' float block, shape (10,) ---
U_POS, U_SPEED, U_DIR, U_MEAN_DIR = 0, 4, 6, 8


def normals_per_slot(n_elements: int, n_users: int = 2) -> int:
    """Standard normals one slot draws before the controller: ``2 U`` (Gauss-Markov) ``+ 2 (2 + 2 N_S)`` (fading)."""
    return 2 * n_users + 2 * (2 + 2 * n_elements)


class FastSlot:
    """The constants of a scenario packed for the kernels, and the glue that calls them.

    :param scenario: the configured scenario (its constants are packed once into :attr:`params`).
    :param obs_mid: observation centre of eq. 18's normalisation, shape ``(3 N + 4,)``.
    :param obs_half: observation half-widths, shape ``(3 N + 4,)``.
    """

    def __init__(self, scenario: Scenario, obs_mid: np.ndarray, obs_half: np.ndarray) -> None:
        config = scenario.config
        rotor = scenario.rotorcraft
        v0_sq = rotor.induced_velocity**2
        a = config.user_memory
        params = np.zeros(N_PARAMS)
        # Each constant is formed with the reference's own operations, so that the kernels' arithmetic
        # matches physics.* operation for operation.
        scalars = {
            P_DT: config.slot_s,
            P_K: scenario.wavenumber,
            P_RHO: scenario.reference_gain,
            P_EXP_MS: config.path_loss_exponent_uav_ris,
            P_EXP_SU: config.path_loss_exponent_ris_user,
            P_EXP_D: config.path_loss_exponent_direct,
            P_BLOCKAGE: 10.0 ** (-scenario.direct_blockage_db / 20.0),
            P_LOS_W: np.sqrt(config.rician_factor / (1.0 + config.rician_factor)),
            P_NLOS_W: np.sqrt(1.0 / (1.0 + config.rician_factor)),
            P_SNR_NUM: scenario.snr_per_unit_gain * 4.0 * np.pi * config.array_efficiency,
            P_SPACING: scenario.ris_spacing,
            P_MIN_SEP: config.min_separation_m,
            P_GM_A: a,
            P_GM_MEAN: config.user_mean_speed_mps,
            P_GM_SPEED_STD: config.user_speed_std_mps,
            P_GM_DIR_STD: config.user_direction_std_rad,
            P_GM_NOISE: np.sqrt(1.0 - a * a),
            P_BLADE: rotor.blade_profile_power,
            P_INDUCED: rotor.induced_power,
            P_TIP_SQ: rotor.tip_speed**2,
            P_V0_4: 4.0 * v0_sq * v0_sq,
            P_V0_2: 2.0 * v0_sq,
            P_PARASITE: 0.5
            * rotor.fuselage_drag_ratio
            * rotor.air_density
            * rotor.rotor_solidity
            * rotor.rotor_disc_area,
            P_HALF_MASS: 0.5 * config.uav_mass_kg,
            P_MG: config.uav_mass_kg * GRAVITY_MPS2,
            P_RATE_W: config.rate_weight,
            P_RATE_SCALE: config.rate_scale_bps,
            P_ENERGY_W: config.energy_weight,
            P_ENERGY_SCALE: scenario.energy_scale,
            P_PROX_W: config.proximity_weight,
            P_BOUND_W: config.boundary_weight,
            P_HALF_DIAG: scenario.area_half_diagonal,
            P_GAIN_NUM: 4.0 * np.pi * config.array_efficiency,
            P_PT: config.transmit_power_w,
            P_NOISE: scenario.noise_power,
            P_BANDWIDTH: config.bandwidth_hz,
            P_QOS_K: config.qos_min_rate_k_bps,
            P_QOS_J: config.qos_min_rate_j_bps,
            P_PENALTY_ADDS: 1.0 if config.infeasible_reward == "add" else 0.0,
        }
        for index, value in scalars.items():
            params[index] = value
        vectors: dict[int, Any] = {
            P_AREA_LO: scenario.area_low,
            P_AREA_HI: scenario.area_high,
            P_RIS_C: scenario.ris_center,
            P_REF: scenario.reference_point,
            P_ROW_AX: RIS_ROW_AXIS,
            P_COL_AX: RIS_COL_AXIS,
            P_ACT_LO: [0.0, config.min_horizontal_speed_mps, -np.pi, -config.max_vertical_speed_mps],
            P_ACT_HI: [1.0, config.max_horizontal_speed_mps, np.pi, config.max_vertical_speed_mps],
        }
        for index, vector in vectors.items():
            values = np.asarray(vector, dtype=float)
            params[index : index + values.size] = values
        self.params = params
        self.regions = np.ascontiguousarray(scenario.user_regions, dtype=float)
        self.obs_mid = np.ascontiguousarray(obs_mid, dtype=float)
        self.obs_half = np.ascontiguousarray(obs_half, dtype=float)
        self.rows, self.cols = config.ris_rows, config.ris_cols
        self.steer = config.steering == "ris"
        self.n_normals = normals_per_slot(config.n_ris_elements)
