"""The simulator core: state and the order of one slot, on plain arrays.

Both public envs are thin views of this class: the PettingZoo ``ParallelEnv`` (per-agent dicts,
physical actions) and the centralised Gymnasium env (joint ``[-1, 1]`` action). One slot:
physical actions -> UAVs move (clipped to the area; eq. 15 energy) and users move (Gauss-Markov)
-> channels drawn from the env's rng -> STAR-RIS controller -> gains and rate -> eq. 21 rewards ->
observation (eq. 18) and info.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .actions import physical_action_bounds
from .config import ScenarioConfig
from .cost import warn_if_slow
from .fast import slot as fast_slot
from .fast.layout import ROW_ENERGY, ROW_SPEED, ROW_TERMS, ROW_TOTAL, U_DIR, U_MEAN_DIR, U_POS, U_SPEED, FastSlot
from .physics.geometry import close_pairs
from .physics.mobility import GaussMarkovParameters, UserMotionState, gauss_markov_step, initial_user_state
from .reference_slot import fly, reference_feasibility, slot_reward_terms
from .reward import TERM_NAMES, difference_rewards, penalty_weight
from .ris_control import Configure, RisConfiguration, RisController, RisProblem, make_controller, slot_configure
from .scenario import Scenario
from .validation import checked_seed, real_array


def observation_scaling(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Centre and half-width of the normalised observation of eq. 18, each shape ``(3 N + 4,)`` (m).

    ``observation = clip((raw - mid) / half, -1, 1)`` with ``raw = [uav_0 x, y, z, ..., user_K x, y, user_J x, y]``:
    UAV coordinates scaled to the flight box, each user's to its own region.
    """
    n = scenario.n_uavs
    mid = np.concatenate(
        [np.tile((scenario.area_low + scenario.area_high) / 2, n), scenario.user_regions.mean(axis=1).reshape(-1)]
    )
    half = np.concatenate(
        [
            np.tile((scenario.area_high - scenario.area_low) / 2, n),
            (np.diff(scenario.user_regions, axis=1) / 2).reshape(-1),
        ]
    )
    return mid, half


@dataclass(frozen=True)
class SlotResult:
    """Outcome of one slot: normalised observation ``(3 N + 4,)`` float32, per-UAV rewards ``(N,)``,
    whether the horizon was reached, and the info dict."""

    observation: np.ndarray
    agent_rewards: np.ndarray
    truncated: bool
    info: dict[str, Any]


def slot_info(
    config: ScenarioConfig,
    *,
    rate_k: float,
    rate_j: float,
    energy: np.ndarray,
    rewards: np.ndarray,
    terms: dict[str, np.ndarray],
    collisions: np.ndarray,
    out_of_bounds: np.ndarray,
    separation_held: np.ndarray,
    ris: RisConfiguration,
    split_mean: float,
    feasible: dict[str, bool],
    positions: np.ndarray,
    user_positions: np.ndarray,
    slot: int,
    difference_rewards: np.ndarray | None = None,
) -> dict[str, Any]:
    """The info dict of one slot, the same on both paths (the QoS constraints 17g-17h are checked here).

    :param config: the scenario (its QoS rates).
    :param rate_k: the K user's rate (bit/s); ``rate_j`` the J user's.
    :param energy: per-UAV slot energy ``E_m`` (J), shape ``(N,)``.
    :param rewards: per-UAV eq. 21 rewards, shape ``(N,)``.
    :param terms: eq. 21's terms by :data:`~.reward.TERM_NAMES`, each shape ``(N,)``.
    :param collisions: per-UAV count of UAVs closer than ``min_separation_m``, int shape ``(N,)``.
    :param out_of_bounds: per-UAV flag of a move clipped to the area, bool shape ``(N,)``.
    :param separation_held: per-UAV flag of a move refused by the separation hold
        (``separation_constraint="hold"``), bool shape ``(N,)``.
    :param ris: the STAR-RIS configuration of the slot (its ``objective`` is reported).
    :param split_mean: mean of ``a^R_s`` over the elements.
    :param feasible: the other constraints' flags by name: ``excitation_17b``, ``area_17c_17e`` (no move
        clipped; under ``area_constraint="geofence"`` the constraint holds whatever the move),
        ``separation_17f``, ``ris_phases_17i``, ``ris_split_17j_17k``.
    :param positions: UAV positions after the move, shape ``(N, 3)`` (m); copied.
    :param user_positions: user positions after the move, shape ``(2, 2)`` (m); copied.
    :param slot: the slot just completed (1-based).
    :param difference_rewards: per-UAV difference rewards (``difference_rewards=True``), shape ``(N,)``; reported
        as ``info["difference_rewards"]`` when given.
    """
    qos_k = bool(rate_k >= config.qos_min_rate_k_bps)
    qos_j = bool(rate_j >= config.qos_min_rate_j_bps)
    constraints = {
        "excitation_17b": feasible["excitation_17b"],
        # eq. 21's O_m: under the geofence a clipped move is not out of the boundary (info["out_of_bounds"] is)
        "area_17c_17e": feasible["area_17c_17e"] or config.area_constraint == "geofence",
        "separation_17f": feasible["separation_17f"],
        "qos_k_17g": qos_k,
        "qos_j_17h": qos_j,
        "ris_phases_17i": feasible["ris_phases_17i"],
        "ris_split_17j_17k": feasible["ris_split_17j_17k"],
    }
    info = {
        "rate_bps": rate_k + rate_j,
        "rate_k_bps": rate_k,
        "rate_j_bps": rate_j,
        "energy_j": energy,
        "agent_rewards": rewards,
        "reward_terms": terms,
        "collisions": collisions,
        "out_of_bounds": out_of_bounds,
        "separation_held": separation_held,
        "qos_met": qos_k and qos_j,
        "ris_objective": ris.objective,
        "ris_reflection_split_mean": split_mean,
        "constraints": constraints,
        "uav_positions": positions.copy(),
        "user_positions": user_positions.copy(),
        "slot": slot,
    }
    if difference_rewards is not None:
        info["difference_rewards"] = difference_rewards
    return info


def _ris_arrays(ris: RisConfiguration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A STAR-RIS configuration as the compiled kernels take it: ``(a^R_s, theta^R_s, theta^T_s)``."""
    return ris.reflection_split, ris.reflection_phase, ris.transmission_phase


class UvaaSimulator:
    """State and dynamics of the STAR-RIS-assisted UVAA system.

    With ``config.fast_path`` (the default) a slot runs through the compiled kernels of
    :mod:`.fast.slot` and the STAR-RIS controller's kernel where it declares one
    (:func:`~.ris_control.slot_configure`); otherwise through the numpy reference (:mod:`.physics`,
    :mod:`.scenario`, :mod:`.reward`, the controller's ``configure``). Both draw the same random numbers
    in the same order and agree to rounding; both build their info with :func:`slot_info`.

    :param config: the scenario.
    """

    def __init__(self, config: ScenarioConfig) -> None:
        warn_if_slow(config)
        self.config = config
        self.scenario = Scenario(config)
        self.controller = make_controller(config)
        self._ris_configure_of: tuple[RisController, Configure] | None = None
        self.mobility = GaussMarkovParameters(
            config.user_memory, config.user_mean_speed_mps, config.user_speed_std_mps, config.user_direction_std_rad
        )
        n = config.n_uavs
        self.action_low, self.action_high = physical_action_bounds(config)
        self.observation_size = (7 if config.observe_phases else 3) * n + 4
        scn = self.scenario
        self._obs_mid, self._obs_half = observation_scaling(scn)
        self.rng = np.random.default_rng()
        self.slot = 0
        self.positions = np.zeros((n, 3))
        self.previous_speed = np.zeros(n)
        self.users: UserMotionState | None = None
        self._fast = FastSlot(scn, self._obs_mid, self._obs_half) if config.fast_path else None
        self._packed_users: tuple[UserMotionState, np.ndarray] | None = None

    @property
    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-UAV physical action bounds ``(low, high)``, each shape ``(4,)``."""
        return self.action_low[0].copy(), self.action_high[0].copy()

    @property
    def velocity_guidance(self) -> dict[str, float | int | str]:
        """What the adaptive velocity transition (eq. 29) needs: index of the horizontal speed in a UAV's
        normalised action (in the ``"cartesian"`` frame, of ``v_x``, followed by ``v_y``), the frame, the speed
        bounds and ``v_me`` (m/s), the guidance spread ``sigma_b`` (m/s) and the Cartesian frame's
        ``velocity_exponent``."""
        return {
            "action_index": 1,
            "frame": self.config.horizontal_action,
            "v_min": float(self.config.min_horizontal_speed_mps),
            "v_max": float(self.config.max_horizontal_speed_mps),
            "v_me": float(self.scenario.max_endurance_speed),
            "sigma": float(self.config.guidance_speed_std_mps),
            "exponent": float(self.config.velocity_exponent),
        }

    def ris_configure(self) -> Configure:
        """What the fast path calls to configure the STAR-RIS: :func:`~.ris_control.slot_configure` of the
        current ``controller`` (looked up again when the controller is replaced)."""
        cached = self._ris_configure_of
        if cached is None or cached[0] is not self.controller:
            cached = (self.controller, slot_configure(self.controller, self.config.fast_path))
            self._ris_configure_of = cached
        return cached[1]

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Start an episode; ``seed`` (None or an integer >= 0) re-seeds the generator that drives the episode."""
        seed = checked_seed(seed)
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        scn = self.scenario
        self.positions = self._initial_positions()
        self.previous_speed = np.zeros(self.config.n_uavs)
        self.users = initial_user_state(scn.user_regions, self.mobility, self.rng)
        self.controller.reset(self.config.n_ris_elements, self.rng)
        self.slot = 0
        return self.observation()

    def reset_info(self) -> dict[str, Any]:
        assert self.users is not None
        return {"uav_positions": self.positions.copy(), "user_positions": self.users.positions.copy()}

    def _initial_positions(self, max_rounds: int = 1000) -> np.ndarray:
        scn, n = self.scenario, self.config.n_uavs
        positions = scn.area_low + self.rng.random((n, 3)) * (scn.area_high - scn.area_low)
        for _ in range(max_rounds):
            close = close_pairs(positions, self.config.min_separation_m)
            redraw = np.triu(close).any(axis=1)
            if not redraw.any():
                return positions
            count = int(redraw.sum())
            positions[redraw] = scn.area_low + self.rng.random((count, 3)) * (scn.area_high - scn.area_low)
        raise ValueError("could not place the UAVs with min_separation_m inside the flight area; enlarge it")

    def observation(self) -> np.ndarray:
        """Normalised global state of eq. 18, float32 in ``[-1, 1]``: shape ``(3 N + 4,)``, or ``(7 N + 4,)`` with
        ``observe_phases`` (:meth:`with_phase_features`)."""
        assert self.users is not None
        raw = np.concatenate([self.positions.reshape(-1), self.users.positions.reshape(-1)])
        return self.with_phase_features(np.clip((raw - self._obs_mid) / self._obs_half, -1.0, 1.0).astype(np.float32))

    def with_phase_features(self, state: np.ndarray) -> np.ndarray:
        """The observation of the current positions from eq. 18's normalised state ``(3 N + 4,)``: the state
        itself, or with ``observe_phases`` each UAV's block ``(x, y, z, cos d_K, sin d_K, cos d_J, sin d_J)``
        (``d``: :meth:`.Scenario.user_phase_offsets`) followed by the users' ``(4,)``, shape ``(7 N + 4,)``."""
        if not self.config.observe_phases:
            return state
        assert self.users is not None
        n = self.config.n_uavs
        offsets = self.scenario.user_phase_offsets(self.positions, self.users.positions)
        blocks = np.empty((n, 7), dtype=np.float32)
        blocks[:, :3] = state[: 3 * n].reshape(n, 3)
        blocks[:, 3::2] = np.cos(offsets).T
        blocks[:, 4::2] = np.sin(offsets).T
        return np.concatenate([blocks.reshape(-1), state[3 * n :]])

    def step(self, actions: np.ndarray) -> SlotResult:
        """Advance one slot.

        :param actions: physical actions ``(I_m, v_m, phi_m, omega_m)`` per UAV, shape ``(N, 4)``.
        :raises ValueError: on a wrong shape, a non-real or a non-finite value (state is left untouched).
        :raises RuntimeError: before ``reset()`` or once the episode has reached ``horizon`` slots.
        """
        actions = self._checked_actions(actions)
        if self._fast is not None:
            return self._step_fast(actions, self._fast)
        return self._step_reference(actions)

    def _checked_actions(self, actions: np.ndarray) -> np.ndarray:
        """``actions`` as a real array, checked against the episode's state, their shape and finiteness.

        :raises ValueError: on a wrong shape, a non-real or a non-finite value.
        :raises RuntimeError: before ``reset()`` or once the episode has reached ``horizon`` slots.
        """
        config = self.config
        if self.users is None:
            raise RuntimeError("step() called before reset()")
        if self.slot >= config.horizon:
            raise RuntimeError(
                f"step() called after the episode ended (slot {self.slot} of horizon={config.horizon}); "
                "call reset() first"
            )
        actions = real_array(actions, "actions")
        if actions.shape != self.action_low.shape:
            raise ValueError(f"actions must have shape {self.action_low.shape} (UAV, 4), got {actions.shape}")
        if not np.isfinite(actions).all():
            bad = sorted({int(m) for m in np.argwhere(~np.isfinite(actions))[:, 0]})
            raise ValueError(f"actions of UAV(s) {bad} contain NaN or infinite values; actions must be finite")
        return actions

    def _step_reference(self, actions: np.ndarray) -> SlotResult:
        """:meth:`step` on the numpy reference, for checked ``actions``: UAVs move, then users, then the radio
        slot (channels and STAR-RIS, drawn from ``rng`` in that order), eq. 21's rewards, the info."""
        config, scn = self.config, self.scenario
        assert self.users is not None
        actions = np.clip(actions, self.action_low, self.action_high)
        currents = actions[:, 0]
        flight = fly(config, scn, self.positions, self.previous_speed, actions)
        users = gauss_markov_step(self.users, scn.user_regions, self.mobility, config.slot_s, self.rng)
        radio = scn.radio_slot(flight.positions, currents, users.positions, self.controller, self.rng)
        sum_rate = float(radio.rates_bps.sum())
        terms = slot_reward_terms(config, scn, flight, sum_rate, self.slot + 1)
        rewards = terms.pop("total")
        differences = None
        if config.difference_rewards:
            without = scn.sum_rates_without_each_uav(flight.positions, currents, users.positions, radio)
            differences = difference_rewards(rewards, terms["rate"], sum_rate, without)
        self.positions, self.previous_speed, self.users = flight.positions, flight.speed_3d, users
        self.slot += 1
        ris = radio.ris
        info = slot_info(
            config,
            rate_k=float(radio.rates_bps[0]),
            rate_j=float(radio.rates_bps[1]),
            energy=flight.energy,
            rewards=rewards,
            terms=terms,
            collisions=flight.collisions,
            out_of_bounds=flight.out_of_bounds,
            separation_held=flight.held,
            ris=ris,
            split_mean=float(ris.reflection_split.mean()),
            feasible=reference_feasibility(currents, flight, ris),
            positions=flight.positions,
            user_positions=users.positions,
            slot=self.slot,
            difference_rewards=differences,
        )
        return SlotResult(self.observation(), rewards, self.slot >= config.horizon, info)

    def _users_vector(self, users: UserMotionState) -> np.ndarray:
        """The users' state packed as :mod:`.fast.slot` expects it, shape ``(10,)``."""
        if self._packed_users is not None and self._packed_users[0] is users:
            return self._packed_users[1]
        parts = (users.positions.reshape(-1), users.speeds, users.directions, users.mean_directions)
        return np.concatenate(parts).astype(float)

    def _before_ris_arguments(
        self, actions: np.ndarray, normals: np.ndarray, penalty: float, fast: FastSlot
    ) -> tuple[Any, ...]:
        """The arguments of :func:`.fast.slot.slot_before_ris` for this slot's state (also timed by the benchmarks)."""
        assert self.users is not None
        return (
            actions,
            np.ascontiguousarray(self.positions, dtype=float),
            np.ascontiguousarray(self.previous_speed, dtype=float),
            self._users_vector(self.users),
            normals,
            fast.regions,
            fast.params,
            fast.obs_mid,
            fast.obs_half,
            fast.rows,
            fast.cols,
            fast.steer,
            penalty,
        )

    def _step_fast(self, actions: np.ndarray, fast: FastSlot) -> SlotResult:
        """:meth:`step` on the compiled path: same draws, same outputs (to rounding) as the reference."""
        config = self.config
        assert self.users is not None
        normals = self.rng.standard_normal(fast.n_normals)  # Gauss-Markov (2 U), then fading (2 (2 + 2 N_S))
        penalty = penalty_weight(config.penalty_epsilon, self.slot + 1, config.penalty_ramp_slots or config.horizon)
        (
            positions,
            currents,
            block,
            collisions,
            out_of_bounds,
            held,
            packed,
            cascade,
            direct,
            observation,
            snr_scale,
            integral,
            flags,
        ) = fast_slot.slot_before_ris(*self._before_ris_arguments(actions, normals, penalty, fast))
        problem = RisProblem(cascade, direct, snr_scale, config.bandwidth_hz)
        ris = self.ris_configure()(problem, self.rng)
        rate_k, rate_j, phases_ok, split_ok, split_mean = fast_slot.slot_after_ris(
            cascade, direct, *_ris_arrays(ris), integral, fast.params, block
        )
        differences = None
        if config.difference_rewards:
            rates_without = (positions, currents, packed, normals, fast.rows, fast.cols, fast.steer, fast.params)
            without = fast_slot.sum_rates_without_each_uav(*rates_without, *_ris_arrays(ris))
            differences = difference_rewards(block[ROW_TOTAL], block[ROW_TERMS], rate_k + rate_j, without)
        users = UserMotionState(
            packed[U_POS:U_SPEED].reshape(2, 2), packed[U_SPEED:U_DIR], packed[U_DIR:U_MEAN_DIR], packed[U_MEAN_DIR:]
        )
        self._packed_users = (users, packed)
        self.positions, self.previous_speed, self.users = positions, block[ROW_SPEED], users
        self.slot += 1
        rewards = block[ROW_TOTAL]
        info = slot_info(
            config,
            rate_k=rate_k,
            rate_j=rate_j,
            energy=block[ROW_ENERGY],
            rewards=rewards,
            terms={name: block[ROW_TERMS + i] for i, name in enumerate(TERM_NAMES)},
            collisions=collisions,
            out_of_bounds=out_of_bounds,
            separation_held=held,
            ris=ris,
            split_mean=split_mean,
            feasible={
                "excitation_17b": flags[0],
                "area_17c_17e": flags[1],
                "separation_17f": flags[2],
                "ris_phases_17i": phases_ok,
                "ris_split_17j_17k": split_ok,
            },
            positions=positions,
            user_positions=users.positions,
            slot=self.slot,
            difference_rewards=differences,
        )
        return SlotResult(self.with_phase_features(observation), rewards, self.slot >= config.horizon, info)
