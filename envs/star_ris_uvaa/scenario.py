"""The scenario: constants derived once from the config, and the radio physics of one slot.

``Scenario`` precomputes everything that does not change within an episode (wavenumber, path-loss
reference, noise, RIS axes, area boxes, the energy model's ``v_me``); ``radio_slot`` chains the
physics kernels for one slot: geometry -> array factor (eq. 3, or the exact model of
``array_model="exact"``) and normalising integral -> UPA responses (``uvaa_links``) -> channels
(fading drawn from ``rng``) -> the STAR-RIS controller -> gains and rates (eqs. 3-13).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import ScenarioConfig
from .physics import array, channels, nearfield, rate, ris
from .physics.energy import max_endurance_speed, max_range_speed, propulsion_power
from .physics.geometry import displacement
from .ris_control import RisConfiguration, RisController, RisProblem

RIS_NORMAL = np.array([0.0, 1.0, 0.0])
"""The STAR-RIS lies in the x-z plane: users with y below its centre are reflected (K), above transmitted (J)."""
RIS_ROW_AXIS = np.array([0.0, 0.0, 1.0])
RIS_COL_AXIS = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class RadioSlot:
    """What one slot's radio physics produced.

    :param rates_bps: per-user rates ``(R_K, R_J)`` (bit/s), shape ``(2,)``.
    :param gains: ``(G_K, G_J)`` (linear), shape ``(2,)``.
    :param ris: the STAR-RIS configuration chosen for the slot.
    :param problem: the slot's STAR-RIS problem (channels as seen by the controller).
    :param normalising_integral: denominator of eqs. 11-12.
    :param fading: the slot's unit complex Gaussians (:meth:`Scenario.channels`), complex shape ``(2 + 2 N_S,)``.
    """

    rates_bps: np.ndarray
    gains: np.ndarray
    ris: RisConfiguration
    problem: RisProblem
    normalising_integral: float
    fading: np.ndarray


@dataclass(frozen=True)
class UvaaLinks:
    """The UVAA's side of one slot (:meth:`Scenario.uvaa_links`).

    :param excitations: ``c_m = I_m exp(j Psi_m)``, complex shape ``(N,)``.
    :param af_users: array factor toward users K and J (eq. 3, or the exact model's), complex shape ``(2,)``.
    :param uvaa_ris: ``h_MS`` (eq. 4), complex shape ``(N_S,)``.
    :param integral: the normalising integral of eqs. 11-12.
    :param uvaa_dist: distances from the UVAA centre to the RIS, user K and user J, shape ``(3,)`` (m).
    :param ris_dist: distances from the RIS to the UVAA centre, user K and user J, shape ``(3,)`` (m).
    :param responses: UPA responses toward the UVAA centre, user K and user J, shape ``(3, N_S)``.
    """

    excitations: np.ndarray
    af_users: np.ndarray
    uvaa_ris: np.ndarray
    integral: float
    uvaa_dist: np.ndarray
    ris_dist: np.ndarray
    responses: np.ndarray


class Scenario:
    """Constants of a configured scenario (all SI units)."""

    def __init__(self, config: ScenarioConfig) -> None:
        self.config = config
        self.n_uavs = config.n_uavs
        self.wavenumber = config.wavenumber_rad_m
        self.reference_gain = config.reference_gain
        self.noise_power = config.noise_power_w
        self.ris_center = np.asarray(config.ris_center_m, dtype=float)
        self.ris_spacing = config.ris_spacing_wavelengths * config.wavelength_m
        self.area_low = np.array([config.uav_area_x_m[0], config.uav_area_y_m[0], config.uav_altitude_m[0]])
        self.area_high = np.array([config.uav_area_x_m[1], config.uav_area_y_m[1], config.uav_altitude_m[1]])
        # (user, corner, axis): [[x_lo, y_lo], [x_hi, y_hi]] for K then J.
        self.user_regions = np.array(
            [
                np.transpose([config.user_k_area_x_m, config.user_k_area_y_m]),
                np.transpose([config.user_j_area_x_m, config.user_j_area_y_m]),
            ],
            dtype=float,
        )
        self.rotorcraft = config.rotorcraft
        self.max_endurance_speed = max_endurance_speed(self.rotorcraft)
        self.max_range_speed = max_range_speed(self.rotorcraft)
        self.hover_power = float(propulsion_power(0.0, self.rotorcraft))
        self.energy_scale = config.energy_scale_j or self.hover_power * config.slot_s
        self.reference_point = np.asarray(config.reference_point, dtype=float)
        self.area_half_diagonal = 0.5 * float(np.linalg.norm(self.area_high - self.area_low))
        self.direct_blockage_db = config.direct_blockage_db
        self.snr_per_unit_gain = config.transmit_power_w / self.noise_power

    def radio_slot(
        self,
        uav_positions: np.ndarray,
        currents: np.ndarray,
        user_positions: np.ndarray,
        controller: RisController,
        rng: np.random.Generator,
    ) -> RadioSlot:
        """Channels, STAR-RIS configuration, gains and rates of one slot.

        :param uav_positions: shape ``(N, 3)`` (m).
        :param currents: excitation weights ``I_m`` in ``[0, 1]``, shape ``(N,)``.
        :param user_positions: ``(x, y)`` of the K and J users, shape ``(2, 2)`` (m), at ground level.
        :param controller: the STAR-RIS agent.
        :param rng: draws the slot's small-scale fading (``2 (2 + 2 N_S)`` normals), then the controller's.
        """
        config = self.config
        links = self.uvaa_links(uav_positions, currents, user_positions)
        fading = channels.sample_complex_gaussian(rng, (2 + 2 * config.n_ris_elements,))
        cascade, direct = self.channels(links, fading)
        integral = links.integral
        snr_scale = 0.0
        if integral > 0.0:
            snr_scale = self.snr_per_unit_gain * 4.0 * np.pi * config.array_efficiency / integral
        problem = RisProblem(cascade, direct, snr_scale, config.bandwidth_hz)
        ris_config = controller.configure(problem, rng)
        rates, gains = self.rates(cascade, direct, integral, ris_config)
        return RadioSlot(rates, gains, ris_config, problem, integral, fading)

    def channels(self, links: UvaaLinks, fading: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The slot's channels for the UVAA's links and the drawn fading: the cascade through each STAR-RIS
        element (eqs. 4, 8-10) and the direct UVAA-user links (eqs. 6-7).

        :param links: the UVAA's side of the slot (:meth:`uvaa_links`).
        :param fading: unit complex Gaussians, the direct links' 2 then the STAR-RIS-user links' ``2 N_S``,
            complex shape ``(2 + 2 N_S,)``.
        :return: ``(cascade (2, N_S), direct (2,))``, complex.
        """
        config = self.config
        direct = channels.uvaa_user_channel(
            links.af_users,
            links.uvaa_dist[1:],
            self.reference_gain,
            config.path_loss_exponent_direct,
            fading[:2],
            self.direct_blockage_db,
        )
        ris_users = channels.ris_user_channel(
            links.ris_dist[1:],
            self.reference_gain,
            config.path_loss_exponent_ris_user,
            config.rician_factor,
            links.responses[1:],
            fading[2:].reshape(2, config.n_ris_elements),
        )
        return rate.cascade_coefficients(links.uvaa_ris, ris_users), direct

    def rates(
        self, cascade: np.ndarray, direct: np.ndarray, integral: float, ris_config: RisConfiguration
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per-user rates and gains under a STAR-RIS configuration (eqs. 1-2, 11-13).

        :param cascade: complex shape ``(2, N_S)``; ``direct``: complex shape ``(2,)``.
        :param integral: the normalising integral of eqs. 11-12.
        :param ris_config: the STAR-RIS configuration.
        :return: ``(rates (2,) bit/s, gains (2,) linear)``.
        """
        config = self.config
        received = rate.received_amplitudes(cascade, ris_config.coefficients(), direct)
        gains = rate.beamforming_gains(received, integral, config.array_efficiency)
        return rate.user_rates(gains, config.transmit_power_w, self.noise_power, config.bandwidth_hz), gains

    def sum_rates_without_each_uav(
        self,
        uav_positions: np.ndarray,
        currents: np.ndarray,
        user_positions: np.ndarray,
        radio: RadioSlot,
    ) -> np.ndarray:
        """``R_-m``: the slot's sum rate with UAV m's excitation weight at 0, for each m, the UAVs where they
        are, the slot's fading and its STAR-RIS configuration held (the numpy reference of the difference
        rewards, :func:`.reward.difference_rewards`).

        :param uav_positions: shape ``(N, 3)`` (m); ``currents``: ``I_m``, shape ``(N,)``.
        :param user_positions: shape ``(2, 2)`` (m).
        :param radio: the slot as :meth:`radio_slot` produced it (its fading and STAR-RIS configuration).
        :return: shape ``(N,)`` (bit/s).
        """
        silenced = np.where(np.eye(len(currents), dtype=bool), 0.0, np.asarray(currents, dtype=float))
        sums = np.empty(len(currents))
        for m, row in enumerate(silenced):  # the reference path; the compiled twin is fast.credit
            links = self.uvaa_links(uav_positions, row, user_positions)
            cascade, direct = self.channels(links, radio.fading)
            sums[m] = self.rates(cascade, direct, links.integral, radio.ris)[0].sum()
        return sums

    def uvaa_links(self, uav_positions: np.ndarray, currents: np.ndarray, user_positions: np.ndarray) -> UvaaLinks:
        """The UVAA's side of one slot under ``config.array_model``: geometry, excitations, the array factor
        toward the users, the UVAA to STAR-RIS channel and the normalising integral (eqs. 3-5, 11-12).

        :param uav_positions: shape ``(N, 3)`` (m).
        :param currents: excitation weights ``I_m`` in ``[0, 1]``, shape ``(N,)``.
        :param user_positions: ``(x, y)`` of the K and J users, shape ``(2, 2)`` (m), at ground level.
        """
        users = np.column_stack([user_positions, np.zeros(2)])
        centre = uav_positions.mean(axis=0)
        # Directions from the UVAA centre to the RIS and the two users (AoDs of eqs. 4, 6, 7).
        uvaa_dirs, uvaa_dist = displacement(centre, np.vstack([self.ris_center, users]))
        # Directions from the RIS to the UVAA centre and the users (AoA of eq. 5, AoDs of eq. 9).
        ris_dirs, ris_dist = displacement(self.ris_center, np.vstack([centre, users]))
        responses = self.ris_response(ris_dirs)
        if self.config.array_model == "exact":
            excitations, af_users, uvaa_ris = self._exact_uvaa_links(uav_positions, centre, currents, users, uvaa_dist)
        else:
            excitations, af_users, uvaa_ris = self._far_field_uvaa_links(
                uav_positions - centre, currents, uvaa_dirs, uvaa_dist, responses[0]
            )
        integral = array.normalising_integral_closed_form(excitations, uav_positions - centre, self.wavenumber)
        return UvaaLinks(excitations, af_users, uvaa_ris, integral, uvaa_dist, ris_dist, responses)

    def user_phase_offsets(self, uav_positions: np.ndarray, user_positions: np.ndarray) -> np.ndarray:
        """Each UAV's phase toward users K and J relative to the whole array's, at unit currents, under
        ``config.array_model`` and ``config.steering`` (:func:`.physics.array.phase_offsets` of each UAV's term
        of eq. 3's sum, or of the exact model's).

        :param uav_positions: shape ``(N, 3)`` (m).
        :param user_positions: ``(x, y)`` of the K and J users, shape ``(2, 2)`` (m), at ground level.
        :return: shape ``(2, N)`` (rad), K's row first.
        """
        config, k = self.config, self.wavenumber
        users = np.column_stack([user_positions, np.zeros(2)])
        centre = uav_positions.mean(axis=0)
        steer = config.steering == "ris"
        if config.array_model == "exact":
            psi = nearfield.exact_steering_phases(uav_positions, self.ris_center, centre, k) if steer else 0.0
            terms = nearfield.path_terms(uav_positions, users, centre, k, config.path_loss_exponent_direct)
            return array.phase_offsets(terms * np.exp(1j * psi))
        relative = uav_positions - centre
        directions, _ = displacement(centre, np.vstack([self.ris_center, users]))
        psi = array.steering_phases(relative, directions[0], k) if steer else 0.0
        return array.phase_offsets(np.exp(1j * (psi + k * (directions[1:] @ relative.T))))

    def ris_response(self, directions: np.ndarray) -> np.ndarray:
        """The STAR-RIS's UPA response (eqs. 5, 9) toward each of ``directions`` (unit vectors from the RIS,
        shape ``(D, 3)``): complex shape ``(D, N_S)``."""
        config = self.config
        return ris.upa_response(
            directions,
            config.ris_rows,
            config.ris_cols,
            self.ris_spacing,
            self.ris_spacing,
            RIS_ROW_AXIS,
            RIS_COL_AXIS,
            self.wavenumber,
        )

    def _far_field_uvaa_links(
        self,
        relative: np.ndarray,
        currents: np.ndarray,
        uvaa_dirs: np.ndarray,
        uvaa_dist: np.ndarray,
        ris_response: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Eqs. 3-4 (``array_model="far_field"``): excitations ``(N,)``, ``AF`` toward the two users ``(2,)``
        and ``h_MS`` ``(N_S,)``, from the UAVs' positions relative to their centre ``(N, 3)`` (m), the unit
        vectors and distances from the centre to the RIS and the users ``(3, 3)``, ``(3,)`` (m) and the UPA
        response toward the centre ``(N_S,)``."""
        config, k = self.config, self.wavenumber
        steer = config.steering == "ris"
        phases = array.steering_phases(relative, uvaa_dirs[0], k) if steer else np.zeros(self.n_uavs)
        excitations = array.element_excitations(currents, phases)
        af = array.array_factor(excitations, relative, uvaa_dirs, k)
        uvaa_ris = channels.uvaa_ris_channel(
            af[0], uvaa_dist[0], self.reference_gain, ris_response, config.path_loss_exponent_uav_ris
        )
        return excitations, af[1:], uvaa_ris

    def _exact_uvaa_links(
        self,
        uav_positions: np.ndarray,
        centre: np.ndarray,
        currents: np.ndarray,
        users: np.ndarray,
        uvaa_dist: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The exact model (``array_model="exact"``, :mod:`.physics.nearfield`): excitations ``(N,)``, the
        exact array factor toward the two users ``(2,)`` and ``h_MS`` ``(N_S,)``, from the UAV positions
        ``(N, 3)``, their centre ``(3,)``, the users ``(2, 3)`` (m) and the centre's distances to the RIS and
        the users ``(3,)`` (m)."""
        config, k = self.config, self.wavenumber
        if config.steering == "ris":
            phases = nearfield.exact_steering_phases(uav_positions, self.ris_center, centre, k)
        else:
            phases = np.zeros(self.n_uavs)
        excitations = array.element_excitations(currents, phases)
        receivers = np.vstack([self.ris_center, users])
        exponents = np.array([config.path_loss_exponent_uav_ris] + 2 * [config.path_loss_exponent_direct])
        terms = nearfield.path_terms(uav_positions, receivers, centre, k, exponents)
        af_users = terms[1:] @ excitations
        to_uavs, _ = displacement(self.ris_center, uav_positions)
        uvaa_ris = nearfield.exact_uvaa_ris_channel(
            terms[0] * excitations,
            float(uvaa_dist[0]),
            self.reference_gain,
            self.ris_response(to_uavs),
            config.path_loss_exponent_uav_ris,
        )
        return excitations, af_users, uvaa_ris
