"""Physical constants and decibel conversions."""

from __future__ import annotations

import numpy as np

TWO_PI = 2.0 * np.pi
"""A full turn (rad): STAR-RIS phases live in ``[0, TWO_PI)`` (constraint 17i)."""

SPEED_OF_LIGHT_MPS = 299_792_458.0
"""Speed of light in vacuum (m/s)."""

GRAVITY_MPS2 = 9.81
"""Gravitational acceleration g (m/s^2), used in the potential-energy term of eq. 15."""

MIN_LINK_DISTANCE_M = 1.0
"""Shortest link distance the path-loss model is applied at (m): its 1 m reference distance. The far-field
law ``rho d^-alpha`` diverges as ``d -> 0`` (a user right below a ground-level STAR-RIS, a UVAA centre on
the RIS), so closer links get the reference gain ``rho`` (the close-in reference-distance convention)."""


def db_to_linear(value_db: float | np.ndarray) -> float | np.ndarray:
    """Power ratio in dB to linear: ``10 ** (value_db / 10)``."""
    return np.power(10.0, np.asarray(value_db, dtype=float) / 10.0)


def linear_to_db(value: float | np.ndarray) -> float | np.ndarray:
    """Linear power ratio to dB: ``10 log10(value)``."""
    return 10.0 * np.log10(np.asarray(value, dtype=float))


def dbm_to_watt(value_dbm: float | np.ndarray) -> float | np.ndarray:
    """Power in dBm to watts: ``10 ** ((value_dbm - 30) / 10)``."""
    return np.power(10.0, (np.asarray(value_dbm, dtype=float) - 30.0) / 10.0)


def watt_to_dbm(value_w: float | np.ndarray) -> float | np.ndarray:
    """Power in watts to dBm."""
    return 10.0 * np.log10(np.asarray(value_w, dtype=float)) + 30.0


def wavelength_m(carrier_hz: float) -> float:
    """Carrier wavelength ``lambda = c / f`` (m) for a carrier frequency in Hz."""
    return SPEED_OF_LIGHT_MPS / carrier_hz


def noise_power_w(noise_psd_dbm_per_hz: float, bandwidth_hz: float) -> float:
    """Thermal noise power ``sigma^2`` (W) of a band: PSD (dBm/Hz) integrated over ``bandwidth_hz`` (Hz)."""
    return float(dbm_to_watt(noise_psd_dbm_per_hz + 10.0 * np.log10(bandwidth_hz)))


def free_space_reference_gain(wavelength: float) -> float:
    """Path-loss coefficient ``rho = (lambda / 4 pi)^2`` at the 1 m reference distance (linear)."""
    return float((wavelength / (4.0 * np.pi)) ** 2)
