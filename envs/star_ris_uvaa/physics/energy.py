"""Rotary-wing UAV propulsion power and 3D slot energy (eqs. 14-15; Zeng, Xu and Zhang 2019)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from .constants import GRAVITY_MPS2


@dataclass(frozen=True)
class RotorcraftParameters:
    """Aerodynamic parameters of the rotary-wing model (Zeng et al. 2019, Table I; paper Sec. VI-A).

    :param profile_drag_coefficient: ``delta`` (dimensionless).
    :param air_density: ``rho`` (kg/m^3).
    :param rotor_solidity: ``s`` (dimensionless).
    :param rotor_disc_area: ``A`` (m^2).
    :param blade_angular_velocity: ``Omega`` (rad/s).
    :param rotor_radius: ``R`` (m).
    :param induced_power_correction: ``k`` (dimensionless).
    :param aircraft_weight: ``W`` (N).
    :param tip_speed: ``U_tip`` (m/s).
    :param induced_velocity: mean rotor-induced velocity in hover ``v_0`` (m/s).
    :param fuselage_drag_ratio: ``d_0`` (dimensionless).
    """

    profile_drag_coefficient: float = 0.012
    air_density: float = 1.225
    rotor_solidity: float = 0.05
    rotor_disc_area: float = 0.503
    blade_angular_velocity: float = 300.0
    rotor_radius: float = 0.4
    induced_power_correction: float = 0.1
    aircraft_weight: float = 20.0
    tip_speed: float = 120.0
    induced_velocity: float = 4.03
    fuselage_drag_ratio: float = 0.6

    @property
    def blade_profile_power(self) -> float:
        """``P_B = (delta / 8) rho s A Omega^3 R^3`` (W)."""
        return (
            self.profile_drag_coefficient
            / 8.0
            * self.air_density
            * self.rotor_solidity
            * self.rotor_disc_area
            * self.blade_angular_velocity**3
            * self.rotor_radius**3
        )

    @property
    def induced_power(self) -> float:
        """``P_I = (1 + k) W^{3/2} / sqrt(2 rho A)`` (W)."""
        return (
            (1.0 + self.induced_power_correction)
            * self.aircraft_weight**1.5
            / np.sqrt(2.0 * self.air_density * self.rotor_disc_area)
        )


def propulsion_power(speed: np.ndarray | float, params: RotorcraftParameters) -> np.ndarray:
    """Propulsion power ``P(v)`` of level flight at horizontal speed ``v`` (eq. 14).

    :param speed: horizontal speed(s) ``v >= 0`` (m/s), any shape.
    :param params: rotorcraft parameters.
    :return: power (W), same shape as ``speed``.
    """
    v = np.asarray(speed, dtype=float)
    v2 = v * v
    v0_sq = params.induced_velocity**2
    blade = params.blade_profile_power * (1.0 + 3.0 * v2 / params.tip_speed**2)
    induced = params.induced_power * np.sqrt(np.sqrt(1.0 + v2 * v2 / (4.0 * v0_sq * v0_sq)) - v2 / (2.0 * v0_sq))
    parasite = (
        0.5 * params.fuselage_drag_ratio * params.air_density * params.rotor_solidity * params.rotor_disc_area * v2 * v
    )
    return blade + induced + parasite


def max_endurance_speed(params: RotorcraftParameters, upper: float = 60.0) -> float:
    """``v_me = argmin_v P(v)``, the speed of least power (m/s), found numerically."""
    result = minimize_scalar(
        lambda v: float(propulsion_power(v, params)),
        bounds=(0.0, upper),
        method="bounded",
        options={"xatol": 1e-9},
    )
    return float(result.x)


def max_range_speed(params: RotorcraftParameters, upper: float = 60.0) -> float:
    """``v_mr = argmin_v P(v) / v``, the speed of least energy per metre (m/s), found numerically."""
    result = minimize_scalar(
        lambda v: float(propulsion_power(v, params)) / v,
        bounds=(1e-3, upper),
        method="bounded",
        options={"xatol": 1e-9},
    )
    return float(result.x)


def slot_energy(
    horizontal_speed: np.ndarray,
    speed: np.ndarray,
    previous_speed: np.ndarray,
    climb: np.ndarray,
    slot_duration: float,
    mass: float,
    params: RotorcraftParameters,
) -> np.ndarray:
    """3D flight energy of one slot (eq. 15).

    ``E = P(v) dt + m (vbar^2 - vbar_prev^2) / 2 + m g (z - z_prev)``. The kinetic and potential
    terms can be negative (descending, slowing down), as in the paper's approximation.

    :param horizontal_speed: ``v(l)``, horizontal speed in the slot, shape ``(N,)`` (m/s).
    :param speed: ``vbar(l)``, 3D speed in the slot, shape ``(N,)`` (m/s).
    :param previous_speed: ``vbar(l-1)``, shape ``(N,)`` (m/s).
    :param climb: altitude change ``z(l) - z(l-1)``, shape ``(N,)`` (m).
    :param slot_duration: ``Delta l`` (s).
    :param mass: ``m_M`` (kg).
    :param params: rotorcraft parameters.
    :return: energy per UAV, shape ``(N,)`` (J).
    """
    kinetic = 0.5 * mass * (np.square(speed) - np.square(previous_speed))
    return propulsion_power(horizontal_speed, params) * slot_duration + kinetic + mass * GRAVITY_MPS2 * climb
