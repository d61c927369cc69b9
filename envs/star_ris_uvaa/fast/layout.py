"""Layouts shared by the fast path's kernels (:mod:`.slot`) and the code that calls them.

The scenario's constants travel to the kernels as one float vector (``FastSlot.params``, indices
``P_*``); each slot's per-UAV results come back as rows of one float block (``ROW_*``), and the users'
state as one vector (``U_*``). :class:`FastSlot` packs a :class:`~star_ris_uvaa.scenario.Scenario` once.

Each layout is one tuple of ``(name, size)`` fields (:data:`PARAM_FIELDS`, :data:`ROW_FIELDS`,
:data:`USER_FIELDS`); the module constant ``name`` is the field's first index, generated from the tuple,
and ``N_PARAMS``, ``N_ROWS``, ``N_USER`` the lengths. To add a constant, append a field to
:data:`PARAM_FIELDS`, fill it in :class:`FastSlot` and read it in a kernel. numba freezes these globals
into the on-disk cache of each kernel module that reads them (:mod:`.slot`, :mod:`.flight`, :mod:`.uvaa`),
which it invalidates only when that file itself changes: after changing a layout, touch those files (or clear
their ``__pycache__``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..physics.constants import GRAVITY_MPS2
from ..reward import TERM_NAMES
from ..scenario import RIS_COL_AXIS, RIS_ROW_AXIS, Scenario

Fields = tuple[tuple[str, int], ...]

PARAM_FIELDS: Fields = (
    ("P_DT", 1),  # slot length (s)
    ("P_K", 1),  # wavenumber (rad/m)
    ("P_RHO", 1),  # reference gain at 1 m
    ("P_EXP_MS", 1),  # path-loss exponents: UVAA-RIS, RIS-user, direct
    ("P_EXP_SU", 1),
    ("P_EXP_D", 1),
    ("P_BLOCKAGE", 1),  # direct-link amplitude factor of the blockage
    ("P_LOS_W", 1),  # Rician LoS and NLoS amplitude weights
    ("P_NLOS_W", 1),
    ("P_SNR_NUM", 1),  # numerator of snr_scale
    ("P_SPACING", 1),  # RIS element spacing (m)
    ("P_MIN_SEP", 1),  # d_min (m)
    ("P_GM_A", 1),  # Gauss-Markov memory, mean speed, speed and direction std, noise scale
    ("P_GM_MEAN", 1),
    ("P_GM_SPEED_STD", 1),
    ("P_GM_DIR_STD", 1),
    ("P_GM_NOISE", 1),
    ("P_BLADE", 1),  # rotorcraft model of eq. 14
    ("P_INDUCED", 1),
    ("P_TIP_SQ", 1),
    ("P_V0_4", 1),
    ("P_V0_2", 1),
    ("P_PARASITE", 1),
    ("P_HALF_MASS", 1),
    ("P_MG", 1),
    ("P_RATE_W", 1),  # eq. 21's weights and scales
    ("P_RATE_SCALE", 1),
    ("P_ENERGY_W", 1),
    ("P_ENERGY_SCALE", 1),
    ("P_PROX_W", 1),
    ("P_BOUND_W", 1),
    ("P_HALF_DIAG", 1),
    ("P_GAIN_NUM", 1),  # 4 pi eta of eqs. 11-12
    ("P_PT", 1),  # transmit power (W), noise power (W), bandwidth (Hz), QoS rates (bit/s)
    ("P_NOISE", 1),
    ("P_BANDWIDTH", 1),
    ("P_QOS_K", 1),
    ("P_QOS_J", 1),
    ("P_AREA_LO", 3),  # flight box corners, RIS centre, reference point, RIS row and column axes (m)
    ("P_AREA_HI", 3),
    ("P_RIS_C", 3),
    ("P_REF", 3),
    ("P_ROW_AX", 3),
    ("P_COL_AX", 3),
    ("P_ACT_LO", 4),  # physical action bounds
    ("P_ACT_HI", 4),
    ("P_PENALTY_ADDS", 1),  # 1.0: eq. 21's penalties are added to the first case (infeasible_reward='add')
    ("P_GEOFENCE", 1),  # 1.0: a move clipped to the box is not penalised by eq. 21 (area_constraint='geofence')
    ("P_HOLD_SEP", 1),  # 1.0: the flight controller holds 17f (separation_constraint='hold')
    ("P_EXACT_ARRAY", 1),  # 1.0: each UAV's own spherical wave (array_model='exact'); 0.0: eq. 3's far field
)
"""The constant parameter vector (see ``FastSlot.params``)."""

ROW_FIELDS: Fields = (
    ("ROW_TERMS", len(TERM_NAMES)),  # the reward terms in reward.TERM_NAMES order
    ("ROW_TOTAL", 1),  # eq. 21 per-UAV reward
    ("ROW_ENERGY", 1),  # E_m of the slot (J)
    ("ROW_SPEED", 1),  # 3D speed of the slot (m/s), the next slot's previous speed
    ("ROW_EARNS", 1),  # 1.0 where the UAV earns eq. 21's first case (feasible, or infeasible_reward='add')
)
"""Rows of the per-UAV float block returned by ``slot_before_ris``, shape ``(N_ROWS, N)``."""

USER_FIELDS: Fields = (
    ("U_POS", 4),  # (x, y) of the K then the J user (m)
    ("U_SPEED", 2),  # speeds (m/s)
    ("U_DIR", 2),  # directions (rad)
    ("U_MEAN_DIR", 2),  # mean directions (rad)
)
"""The users' float vector, shape ``(N_USER,)``."""


def field_offsets(fields: Fields) -> tuple[dict[str, int], int]:
    """First index of each field laid out in order, and the total length."""
    offsets, total = {}, 0
    for name, size in fields:
        if name in offsets or size < 1:
            raise ValueError(f"layout field {name!r}: names must be unique and sizes >= 1")
        offsets[name], total = total, total + size
    return offsets, total


_PARAM_OFFSETS, N_PARAMS = field_offsets(PARAM_FIELDS)
_ROW_OFFSETS, N_ROWS = field_offsets(ROW_FIELDS)
_USER_OFFSETS, N_USER = field_offsets(USER_FIELDS)
globals().update(_PARAM_OFFSETS, **_ROW_OFFSETS, **_USER_OFFSETS)  # P_DT = 0, ..., ROW_TERMS = 0, ..., U_POS = 0


def __getattr__(name: str) -> int:
    """Tells type checkers that the generated ``P_*``, ``ROW_*`` and ``U_*`` are ints (none is missing at run time)."""
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def pack(fields: Fields, values: dict[str, Any]) -> np.ndarray:
    """The float vector of a layout: each field's value (a float, or a sequence of its size) at its offset.

    :raises ValueError: unless ``values`` fills exactly the layout's fields, each with its size.
    """
    if set(values) != {name for name, _ in fields}:
        raise ValueError(f"layout values do not match its fields: {sorted(set(values) ^ {n for n, _ in fields})}")
    offsets, total = field_offsets(fields)
    vector = np.zeros(total)
    for name, size in fields:
        value = np.asarray(values[name], dtype=float).reshape(-1)
        if value.size != size:
            raise ValueError(f"layout field {name!r} takes {size} value(s), got {value.size}")
        vector[offsets[name] : offsets[name] + size] = value
    return vector


def normals_per_slot(n_elements: int, n_users: int = 2) -> int:
    """Standard normals one slot draws before the controller: ``2 U`` (Gauss-Markov) ``+ 2 (2 + 2 N_S)`` (fading)."""
    return 2 * n_users + 2 * (2 + 2 * n_elements)


class FastSlot:
    """The constants of a scenario packed for the kernels, and the glue that calls them.

    :param scenario: the configured scenario (its constants are packed once into ``params``).
    :param obs_mid: observation centre of eq. 18's normalisation, shape ``(3 N + 4,)``.
    :param obs_half: observation half-widths, shape ``(3 N + 4,)``.
    """

    def __init__(self, scenario: Scenario, obs_mid: np.ndarray, obs_half: np.ndarray) -> None:
        config = scenario.config
        rotor = scenario.rotorcraft
        v0_sq = rotor.induced_velocity**2
        a = config.user_memory
        # Each constant is formed with the reference's own operations, so that the kernels' arithmetic
        # matches physics.* operation for operation.
        values: dict[str, Any] = {
            "P_DT": config.slot_s,
            "P_K": scenario.wavenumber,
            "P_RHO": scenario.reference_gain,
            "P_EXP_MS": config.path_loss_exponent_uav_ris,
            "P_EXP_SU": config.path_loss_exponent_ris_user,
            "P_EXP_D": config.path_loss_exponent_direct,
            "P_BLOCKAGE": 10.0 ** (-scenario.direct_blockage_db / 20.0),
            "P_LOS_W": np.sqrt(config.rician_factor / (1.0 + config.rician_factor)),
            "P_NLOS_W": np.sqrt(1.0 / (1.0 + config.rician_factor)),
            "P_SNR_NUM": scenario.snr_per_unit_gain * 4.0 * np.pi * config.array_efficiency,
            "P_SPACING": scenario.ris_spacing,
            "P_MIN_SEP": config.min_separation_m,
            "P_GM_A": a,
            "P_GM_MEAN": config.user_mean_speed_mps,
            "P_GM_SPEED_STD": config.user_speed_std_mps,
            "P_GM_DIR_STD": config.user_direction_std_rad,
            "P_GM_NOISE": np.sqrt(1.0 - a * a),
            "P_BLADE": rotor.blade_profile_power,
            "P_INDUCED": rotor.induced_power,
            "P_TIP_SQ": rotor.tip_speed**2,
            "P_V0_4": 4.0 * v0_sq * v0_sq,
            "P_V0_2": 2.0 * v0_sq,
            "P_PARASITE": 0.5
            * rotor.fuselage_drag_ratio
            * rotor.air_density
            * rotor.rotor_solidity
            * rotor.rotor_disc_area,
            "P_HALF_MASS": 0.5 * config.uav_mass_kg,
            "P_MG": config.uav_mass_kg * GRAVITY_MPS2,
            "P_RATE_W": config.rate_weight,
            "P_RATE_SCALE": config.rate_scale_bps,
            "P_ENERGY_W": config.energy_weight,
            "P_ENERGY_SCALE": scenario.energy_scale,
            "P_PROX_W": config.proximity_weight,
            "P_BOUND_W": config.boundary_weight,
            "P_HALF_DIAG": scenario.area_half_diagonal,
            "P_GAIN_NUM": 4.0 * np.pi * config.array_efficiency,
            "P_PT": config.transmit_power_w,
            "P_NOISE": scenario.noise_power,
            "P_BANDWIDTH": config.bandwidth_hz,
            "P_QOS_K": config.qos_min_rate_k_bps,
            "P_QOS_J": config.qos_min_rate_j_bps,
            "P_PENALTY_ADDS": 1.0 if config.infeasible_reward == "add" else 0.0,
            "P_GEOFENCE": 1.0 if config.area_constraint == "geofence" else 0.0,
            "P_HOLD_SEP": 1.0 if config.separation_constraint == "hold" else 0.0,
            "P_EXACT_ARRAY": 1.0 if config.array_model == "exact" else 0.0,
            "P_AREA_LO": scenario.area_low,
            "P_AREA_HI": scenario.area_high,
            "P_RIS_C": scenario.ris_center,
            "P_REF": scenario.reference_point,
            "P_ROW_AX": RIS_ROW_AXIS,
            "P_COL_AX": RIS_COL_AXIS,
            "P_ACT_LO": [0.0, config.min_horizontal_speed_mps, -np.pi, -config.max_vertical_speed_mps],
            "P_ACT_HI": [1.0, config.max_horizontal_speed_mps, np.pi, config.max_vertical_speed_mps],
        }
        params = pack(PARAM_FIELDS, values)
        self.params = params
        self.regions = np.ascontiguousarray(scenario.user_regions, dtype=float)
        self.obs_mid = np.ascontiguousarray(obs_mid, dtype=float)
        self.obs_half = np.ascontiguousarray(obs_half, dtype=float)
        self.rows, self.cols = config.ris_rows, config.ris_cols
        self.steer = config.steering == "ris"
        self.n_normals = normals_per_slot(config.n_ris_elements)
