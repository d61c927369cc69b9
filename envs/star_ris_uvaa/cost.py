"""What one slot of a scenario costs, estimated before it runs, and a warning when it will be slow.

The compiled slot's time grows with the STAR-RIS agent's search (ATSO scores ``K = amplitude x phase``
candidates for each of the ``N_S`` elements at every temperature step) and with the pairs of UAVs that the
flight controller checks (``N_M^2``). :func:`estimate_slot_seconds` is the linear model

    t = T_FIXED + T_ELEMENT_CANDIDATE * N_S * K + T_UAV_PAIR * N_M^2

whose coefficients were fitted to the fast path's slot times on the 2-core development machine (the
default scenario, ``N_S`` up to 9,600, ``K`` up to 81, ``N_M`` up to 256; docs/performance.md). Another
machine scales them; the ratios hold. :class:`SlowScenarioWarning` is raised (as a warning) by the
simulator when the estimate passes :data:`SLOW_SLOT_SECONDS`.
"""

from __future__ import annotations

import warnings

from .config import ScenarioConfig

#: Seconds of one slot that do not grow with the scenario's size.
T_FIXED = 3e-4
#: Seconds per STAR-RIS element and ATSO candidate.
T_ELEMENT_CANDIDATE = 5.5e-8
#: Seconds per pair of UAVs.
T_UAV_PAIR = 2.5e-8
#: A slot estimated to take longer than this (s) is warned about.
SLOW_SLOT_SECONDS = 1.0


class SlowScenarioWarning(UserWarning):
    """A scenario whose slots will be very slow (see :func:`estimate_slot_seconds`)."""


def estimate_slot_seconds(config: ScenarioConfig) -> float:
    """The estimated wall time of one compiled slot (s) on the development machine (module docstring)."""
    elements = config.ris_rows * config.ris_cols
    candidates = config.atso_amplitude_candidates * config.atso_phase_candidates
    return T_FIXED + T_ELEMENT_CANDIDATE * elements * candidates + T_UAV_PAIR * config.n_uavs**2


def warn_if_slow(config: ScenarioConfig) -> float:
    """Warn (:class:`SlowScenarioWarning`) when a slot is estimated to take over :data:`SLOW_SLOT_SECONDS`;
    return the estimate (s)."""
    seconds = estimate_slot_seconds(config)
    if seconds > SLOW_SLOT_SECONDS:
        episode_hours = seconds * config.horizon / 3600
        warnings.warn(
            f"this scenario's slot is estimated at {seconds:.0f} s ({episode_hours:.1f} h per {config.horizon}-slot "
            f"episode on a 2-core machine): {config.ris_rows} x {config.ris_cols} STAR-RIS elements x "
            f"{config.atso_amplitude_candidates} x {config.atso_phase_candidates} ATSO candidates, "
            f"{config.n_uavs} UAVs; fewer elements or candidates make it faster",
            SlowScenarioWarning,
            stacklevel=3,
        )
    return seconds
