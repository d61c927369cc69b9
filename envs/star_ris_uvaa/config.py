"""Scenario configuration: one frozen, validated dataclass with a unit on every field.

Defaults follow the paper (Sec. VI-A) and, where it is silent, docs/modelling.md (marked ``*``).
``ScenarioConfig.from_kwargs(**kwargs)`` rejects unknown keys; every field is range-checked on
construction, and errors name the field and its allowed range. Every range is bounded (coordinates
within :data:`MAX_COORDINATE_M`, weights within :data:`MAX_WEIGHT`, ...), so that no accepted config
can overflow to ``inf`` or ``NaN`` in a slot.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .physics.constants import free_space_reference_gain, noise_power_w, wavelength_m
from .physics.energy import RotorcraftParameters
from .ris_control.registry import CONTROLLER_NAMES

Interval = tuple[float, float]

ATSO_OBJECTIVES = ("sum_rate", "paper_power")
STEERING_MODES = ("ris", "none")
ARRAY_MODELS = ("far_field", "exact")
INFEASIBLE_REWARDS = ("replace", "add")
HORIZONTAL_ACTIONS = ("polar", "cartesian")
AREA_CONSTRAINTS = ("penalty", "geofence")
SEPARATION_CONSTRAINTS = ("penalty", "hold")
#: ``residual_base``: no base (absolute actions), or the scripted policy a residual action corrects.
RESIDUAL_BASES = ("none", "hover", "toward_ris", "best_scripted")

#: Largest ``|coordinate|`` of an area, the STAR-RIS or the reference point (m): 1000 km.
MAX_COORDINATE_M = 1e6
#: Highest UAV altitude (m).
MAX_ALTITUDE_M = 1e4
#: Narrowest area interval (m): a region must be at least 1 mm wide (observations divide by its half-width).
MIN_INTERVAL_WIDTH_M = 1e-3
#: Largest reward weight (lambda_1, lambda_2, zeta_1, zeta_2).
MAX_WEIGHT = 1e6
#: Largest rate in the config (QoS thresholds, the rate scale) (bit/s).
MAX_RATE_BPS = 1e15


def _f(default: Any, unit: str, low: float | None = None, high: float | None = None, **extra: Any) -> Any:
    """A dataclass field with a unit and an allowed closed range ``[low, high]`` (None = unbounded)."""
    return field(default=default, metadata={"unit": unit, "low": low, "high": high, **extra})


@dataclass(frozen=True)
class ScenarioConfig:
    """All parameters of the STAR-RIS-assisted UVAA scenario (units in each field's metadata)."""

    # --- UAV swarm (UVAA) ---
    n_uavs: int = _f(8, "UAVs", 1, 256, integer=True)
    uav_area_x_m: Interval = _f((1450.0, 1550.0), "m", -MAX_COORDINATE_M, MAX_COORDINATE_M, interval=True)
    # * RIS side, same as the K users
    uav_area_y_m: Interval = _f((1350.0, 1450.0), "m", -MAX_COORDINATE_M, MAX_COORDINATE_M, interval=True)
    uav_altitude_m: Interval = _f((60.0, 90.0), "m", 0.0, MAX_ALTITUDE_M, interval=True)
    min_separation_m: float = _f(0.5, "m", 0.0, 1e4)
    max_horizontal_speed_mps: float = _f(20.0, "m/s", 0.0, 100.0)  # * above v_mr = 18.3 m/s
    min_horizontal_speed_mps: float = _f(0.0, "m/s", 0.0, 100.0)
    max_vertical_speed_mps: float = _f(5.0, "m/s", 0.0, 50.0)  # *
    # * frame of every view's horizontal action: (v_x, v_y), or (speed, heading) as written in eq. 19 ("polar");
    # docs/modelling.md sec. 8
    horizontal_action: str = _f("cartesian", "-", choices=HORIZONTAL_ACTIONS)
    # * exponent p of the Cartesian frame's normalised velocity: (v_x, v_y) = v_max r^(p - 1) (a_1, a_2) with
    # r = |(a_1, a_2)|, and omega = omega_max |a_3|^(p - 1) a_3; 1 is linear, 3 turns small actions into
    # centimetre moves while +-1 still flies at full speed; docs/modelling.md sec. 8
    velocity_exponent: float = _f(1.0, "-", 1.0, 5.0)
    # * how 17c-17e hold: the flight controller's geofence clips a move leaving the box and eq. 21 does not
    # penalise it ("geofence"), or the move is clipped and also penalised by eq. 21 as O_m = 1 ("penalty");
    # info["out_of_bounds"] flags the clipped moves in both; docs/modelling.md sec. 6
    area_constraint: str = _f("geofence", "-", choices=AREA_CONSTRAINTS)
    # * how 17f holds: eq. 21's collision penalty on UAVs closer than min_separation_m ("penalty"), or also the
    # flight controller's separation hold: a UAV whose move would end closer than that to another stays where
    # it was for the slot, and eq. 21 sees no collision ("hold"); docs/modelling.md sec. 6
    separation_constraint: str = _f("hold", "-", choices=SEPARATION_CONSTRAINTS)
    steering: str = _f("ris", "-", choices=STEERING_MODES)  # * docs/modelling.md sec. 3
    # * the UVAA's radiation: eq. 3's far-field array factor ("far_field", the paper), or each UAV's own spherical
    # wave to the STAR-RIS and to each user, steering co-phased at the STAR-RIS ("exact"); docs/modelling.md sec. 3
    array_model: str = _f("far_field", "-", choices=ARRAY_MODELS)
    # * what a UAV's block of the observation holds: its position (eq. 18 as written, False), or also the cosine
    # and sine of its phase toward each user relative to the array's (Scenario.user_phase_offsets), the geometry
    # that decides whether it adds to or cancels the array's field (True); docs/modelling.md sec. 8
    observe_phases: bool = _f(False, "-", boolean=True)
    # * the frame of every view's action: absolute (eq. 19, "none"), or a correction to what the named scripted
    # policy does in the slot (residual policy learning): UAV m's block is (dI, dx, dy, dz), I_m = clip(I_base +
    # dI, 0, 1) and its move the base's plus (dx, dy, dz) m; docs/modelling.md sec. 8
    residual_base: str = _f("none", "-", choices=RESIDUAL_BASES)
    residual_offset_m: float = _f(0.02, "m", 0.0, 100.0)  # * largest |dx|, |dy|, |dz| of a residual action
    residual_excitation: float = _f(1.0, "-", 0.0, 1.0)  # * largest |dI| of a residual action
    # --- STAR-RIS ---
    ris_rows: int = _f(6, "elements", 1, 1024, integer=True)  # * 6 x 10 = 60 elements
    ris_cols: int = _f(10, "elements", 1, 1024, integer=True)
    ris_center_m: tuple[float, float, float] = _f(
        (1500.0, 1500.0, 20.0), "m", -MAX_COORDINATE_M, MAX_COORDINATE_M, vector=True
    )
    ris_spacing_wavelengths: float = _f(0.5, "lambda", 0.01, 10.0)  # *
    ris_controller: str = _f("atso", "-", choices=CONTROLLER_NAMES)  # the built-in ones + register_controller()
    # --- users (one per side*) ---
    user_k_area_x_m: Interval = _f((1480.0, 1530.0), "m", -MAX_COORDINATE_M, MAX_COORDINATE_M, interval=True)
    user_k_area_y_m: Interval = _f((1400.0, 1490.0), "m", -MAX_COORDINATE_M, MAX_COORDINATE_M, interval=True)
    user_j_area_x_m: Interval = _f((1480.0, 1530.0), "m", -MAX_COORDINATE_M, MAX_COORDINATE_M, interval=True)
    user_j_area_y_m: Interval = _f((1510.0, 1600.0), "m", -MAX_COORDINATE_M, MAX_COORDINATE_M, interval=True)
    user_memory: float = _f(0.8, "-", 0.0, 1.0)  # * Gauss-Markov a
    user_mean_speed_mps: float = _f(1.0, "m/s", 0.0, 50.0)  # *
    user_speed_std_mps: float = _f(0.5, "m/s", 0.0, 50.0)  # *
    user_direction_std_rad: float = _f(0.3, "rad", 0.0, 2.0 * math.pi)  # *
    # --- radio ---
    carrier_hz: float = _f(2.4e9, "Hz", 1e6, 1e12)
    transmit_power_w: float = _f(0.1, "W", 0.0, 1e3)
    bandwidth_hz: float = _f(2e6, "Hz", 1.0, 1e11)
    noise_psd_dbm_per_hz: float = _f(-155.0, "dBm/Hz", -250.0, 0.0)
    path_loss_exponent_uav_ris: float = _f(2.0, "-", 1.0, 6.0)
    path_loss_exponent_ris_user: float = _f(2.7, "-", 1.0, 6.0)
    path_loss_exponent_direct: float = _f(3.6, "-", 1.0, 6.0)
    rician_factor: float = _f(3.0, "linear", 0.0, 1e6)  # *
    direct_blockage_db: float = _f(0.0, "dB", 0.0, 200.0)  # * extra loss on the direct links
    array_efficiency: float = _f(1.0, "-", 0.0, 1.0)  # *
    qos_min_rate_k_bps: float = _f(1e5, "bit/s", 0.0, MAX_RATE_BPS)  # * constraint 17g
    qos_min_rate_j_bps: float = _f(1e5, "bit/s", 0.0, MAX_RATE_BPS)  # * constraint 17h
    # --- UAV energy (eqs. 14-15) ---
    uav_mass_kg: float = _f(2.0, "kg", 0.01, 1e3)
    aircraft_weight_n: float = _f(20.0, "N", 0.01, 1e4)
    rotor_tip_speed_mps: float = _f(120.0, "m/s", 1.0, 1e3)
    rotor_induced_velocity_mps: float = _f(4.03, "m/s", 0.01, 100.0)
    air_density_kg_m3: float = _f(1.225, "kg/m^3", 0.01, 10.0)
    rotor_disc_area_m2: float = _f(0.503, "m^2", 1e-3, 100.0)
    fuselage_drag_ratio: float = _f(0.6, "-", 0.0, 10.0)
    rotor_solidity: float = _f(0.05, "-", 0.0, 1.0)
    profile_drag_coefficient: float = _f(0.012, "-", 0.0, 1.0)
    blade_angular_velocity_rad_s: float = _f(300.0, "rad/s", 0.0, 1e4)
    rotor_radius_m: float = _f(0.4, "m", 0.0, 10.0)
    induced_power_correction: float = _f(0.1, "-", 0.0, 10.0)
    # --- time ---
    slot_s: float = _f(1.0, "s", 1e-3, 100.0)  # *
    horizon: int = _f(100, "slots", 1, 1_000_000, integer=True)  # *
    # --- ATSO (Algorithm 1) ---
    atso_t_init: float = _f(1.0, "-", 1e-6, 1e6)
    atso_cooling: float = _f(0.95, "-", 0.0, 1.0)
    atso_t_min: float = _f(0.1, "-", 0.0, 1e6)
    atso_amplitude_candidates: int = _f(3, "candidates", 1, 65, integer=True, odd=True)  # *
    atso_phase_candidates: int = _f(5, "candidates", 1, 65, integer=True, odd=True)  # *
    atso_amplitude_spread: float = _f(0.5, "-", 0.0, 1.0)  # * split step at T = 1
    atso_phase_spread_rad: float = _f(math.pi, "rad", 0.0, math.pi)  # * phase step at T = 1
    atso_selection_scale: float = _f(0.05, "-", 1e-6, 1e3)  # * kappa of the candidate draw
    atso_objective: str = _f("sum_rate", "-", choices=ATSO_OBJECTIVES)
    # --- reward (eqs. 16, 21) ---
    rate_weight: float = _f(1.0, "-", 0.0, MAX_WEIGHT)  # lambda_1
    energy_weight: float = _f(1.0, "-", 0.0, MAX_WEIGHT)  # lambda_2
    rate_scale_bps: float = _f(1e6, "bit/s", 1e-9, MAX_RATE_BPS)  # * R enters eta as R / rate_scale
    # * E enters eta as E / scale; 0 = hover energy P(0) dt
    energy_scale_j: float = _f(0.0, "J", 1e-6, 1e12, zero_allowed=True)
    proximity_weight: float = _f(0.2, "-", 0.0, MAX_WEIGHT)  # * zeta_1
    boundary_weight: float = _f(0.2, "-", 0.0, MAX_WEIGHT)  # * zeta_2
    reference_point_m: tuple[float, float, float] | None = _f(
        None, "m", -MAX_COORDINATE_M, MAX_COORDINATE_M, vector=True, optional=True
    )  # * xi
    penalty_epsilon: float = _f(0.5, "-", 0.0, 1.0)  # * epsilon
    penalty_ramp_slots: int = _f(0, "slots", 0, 1_000_000, integer=True)  # * t_max; 0 = the horizon
    # "replace": an infeasible UAV gets only the penalties (eq. 21 as written); "add": it keeps eta and the
    # guidance terms and the penalties are added (docs/modelling.md, "Infeasible slots")
    infeasible_reward: str = _f("replace", "-", choices=INFEASIBLE_REWARDS)
    # * also report each UAV's difference reward in info["difference_rewards"]: eq. 21's reward with the rate term
    # lambda_1 (R - R_-m) / R_0, R_-m the slot's sum rate with UAV m silent and the STAR-RIS held (N more rate
    # evaluations a slot); the env's own reward stays eq. 21's; docs/modelling.md sec. 6
    difference_rewards: bool = _f(False, "-", boolean=True)
    # --- adaptive velocity transition (eq. 29), published for the learner ---
    guidance_speed_std_mps: float = _f(1.0, "m/s", 0.0, 100.0)  # * sigma_b
    # --- simulation ---
    fast_path: bool = _f(
        True, "-", boolean=True
    )  # compiled slot and controller kernels (fast/); False = numpy reference

    def __post_init__(self) -> None:
        for spec in dataclasses.fields(self):
            value = getattr(self, spec.name)
            _validate_field(spec, value)
            # Store plain Python types: an integral float (``n_uavs=4.0``) becomes an int, numpy scalars
            # become int / float, and sequences become tuples of floats.
            object.__setattr__(self, spec.name, _normalised(spec, value))
        pairs = [("min_horizontal_speed_mps", "max_horizontal_speed_mps")]
        for low_name, high_name in pairs:
            if getattr(self, low_name) > getattr(self, high_name):
                raise ValueError(f"{low_name} must be <= {high_name}")
        if self.velocity_exponent != 1.0 and self.horizontal_action != "cartesian":
            raise ValueError(
                f"velocity_exponent={self.velocity_exponent} needs horizontal_action='cartesian' (the polar frame's "
                f"speed is affine), got horizontal_action={self.horizontal_action!r}"
            )
        if self.residual_base != "none" and (self.horizontal_action != "cartesian" or self.velocity_exponent != 1.0):
            raise ValueError(
                f"residual_base={self.residual_base!r} replaces the action frame, so horizontal_action and "
                f"velocity_exponent do not act there: leave them at 'cartesian' and 1.0, got "
                f"horizontal_action={self.horizontal_action!r}, velocity_exponent={self.velocity_exponent}"
            )
        if self.atso_t_min > self.atso_t_init:
            raise ValueError(f"atso_t_min must be in [0, atso_t_init={self.atso_t_init}], got {self.atso_t_min}")
        ris_y = self.ris_center_m[1]
        sides = (
            ("user_k_area_y_m", self.user_k_area_y_m[1] <= ris_y, "<="),
            ("uav_area_y_m", self.uav_area_y_m[1] <= ris_y, "<="),
            ("user_j_area_y_m", self.user_j_area_y_m[0] >= ris_y, ">="),
        )
        for name, ok, relation in sides:
            if not ok:
                raise ValueError(
                    f"{name} must satisfy y {relation} {ris_y}, the STAR-RIS plane y = ris_center_m[1] (UAVs and "
                    f"user K on the reflection side, user J on the transmission side); got {getattr(self, name)}"
                )
        if self.reference_point_m is not None and not self._inside_area(self.reference_point_m):
            raise ValueError("reference_point_m must lie inside the UAV flight area (uav_area_*, uav_altitude_m)")

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> ScenarioConfig:
        """Build a config from keyword overrides, rejecting unknown keys with the list of valid ones."""
        known = {spec.name for spec in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ValueError(f"unknown ScenarioConfig field(s) {unknown}; valid fields: {sorted(known)}")
        converted: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in kwargs.items()}
        return cls(**converted)

    def replace(self, **changes: Any) -> ScenarioConfig:
        """A copy with some fields changed (validated like the constructor)."""
        return ScenarioConfig.from_kwargs(**{**dataclasses.asdict(self), **changes})

    def _inside_area(self, point: tuple[float, ...]) -> bool:
        bounds = (self.uav_area_x_m, self.uav_area_y_m, self.uav_altitude_m)
        return all(lo <= p <= hi for p, (lo, hi) in zip(point, bounds))

    # --- derived quantities (units in the names) ---
    @property
    def n_ris_elements(self) -> int:
        """``N_S = rows x cols``."""
        return self.ris_rows * self.ris_cols

    @property
    def wavelength_m(self) -> float:
        """``lambda = c / f`` (m)."""
        return wavelength_m(self.carrier_hz)

    @property
    def wavenumber_rad_m(self) -> float:
        """``k = 2 pi / lambda`` (rad/m)."""
        return 2.0 * math.pi / self.wavelength_m

    @property
    def reference_gain(self) -> float:
        """``rho = (lambda / 4 pi)^2`` at 1 m (linear)."""
        return free_space_reference_gain(self.wavelength_m)

    @property
    def noise_power_w(self) -> float:
        """``sigma^2`` over the band (W)."""
        return noise_power_w(self.noise_psd_dbm_per_hz, self.bandwidth_hz)

    @property
    def rotorcraft(self) -> RotorcraftParameters:
        """The energy model's parameters."""
        return RotorcraftParameters(
            profile_drag_coefficient=self.profile_drag_coefficient,
            air_density=self.air_density_kg_m3,
            rotor_solidity=self.rotor_solidity,
            rotor_disc_area=self.rotor_disc_area_m2,
            blade_angular_velocity=self.blade_angular_velocity_rad_s,
            rotor_radius=self.rotor_radius_m,
            induced_power_correction=self.induced_power_correction,
            aircraft_weight=self.aircraft_weight_n,
            tip_speed=self.rotor_tip_speed_mps,
            induced_velocity=self.rotor_induced_velocity_mps,
            fuselage_drag_ratio=self.fuselage_drag_ratio,
        )

    @property
    def reference_point(self) -> tuple[float, float, float]:
        """Boundary-avoidance reference point ``xi`` (m); the centre of the flight area by default."""
        if self.reference_point_m is not None:
            return self.reference_point_m
        x, y, z = self.uav_area_x_m, self.uav_area_y_m, self.uav_altitude_m
        return ((x[0] + x[1]) / 2, (y[0] + y[1]) / 2, (z[0] + z[1]) / 2)


def _range_text(low: float | None, high: float | None, zero_allowed: bool = False) -> str:
    text = f"[{'-inf' if low is None else low}, {'inf' if high is None else high}]"
    return f"0 or {text}" if zero_allowed else text


def _check_number(name: str, value: Any, meta: Any) -> None:
    integer = meta.get("integer", False)
    low, high, zero_allowed = meta["low"], meta["high"], meta.get("zero_allowed", False)
    allowed = _range_text(low, high, zero_allowed)
    kind = "an integer" if integer else "a number"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(
            f"{name} must be {kind} in {allowed} ({meta['unit']}), got {value!r} of type {type(value).__name__}"
        )
    try:
        number = float(value)
    except OverflowError:
        shown = f"an integer of {len(str(value))} digits" if isinstance(value, numbers.Integral) else repr(value)
        raise ValueError(f"{name} must be in {allowed} ({meta['unit']}), got {shown}: too large for a float") from None
    if integer and not number.is_integer():
        raise ValueError(f"{name} must be {kind} in {allowed}, got {value!r}")
    if zero_allowed and number == 0.0:
        return
    if not math.isfinite(number) or (low is not None and number < low) or (high is not None and number > high):
        raise ValueError(f"{name} must be in {allowed} ({meta['unit']}), got {value!r}")
    if meta.get("odd") and int(number) % 2 == 0:
        raise ValueError(f"{name} must be odd (so the current value is a candidate), got {value!r}")


def _normalised(spec: dataclasses.Field, value: Any) -> Any:
    """A validated value as a plain Python ``int``, ``float``, ``str``, ``bool`` or tuple of floats (or None)."""
    meta = spec.metadata
    if meta.get("boolean"):
        return bool(value)
    if value is None:
        return value
    if "choices" in meta:
        return str(value)
    if meta.get("interval") or meta.get("vector"):
        return tuple(float(item) for item in value)
    return int(value) if meta.get("integer", False) else float(value)


def _validate_field(spec: dataclasses.Field, value: Any) -> None:
    name, meta = spec.name, spec.metadata
    if value is None and meta.get("optional"):
        return
    if meta.get("boolean"):
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"{name} must be a bool (True or False), got {value!r}")
        return
    if "choices" in meta:
        # A str (numpy's str_ is one); anything else, a numpy array included, is refused before comparing.
        if not isinstance(value, str) or value not in meta["choices"]:
            raise ValueError(f"{name} must be one of the strings {list(meta['choices'])}, got {value!r}")
        return
    if meta.get("interval") or meta.get("vector"):
        size = 2 if meta.get("interval") else 3
        if not isinstance(value, (tuple, list)) or len(value) != size:
            raise ValueError(f"{name} must be a sequence of {size} numbers ({meta['unit']}), got {value!r}")
        for item in value:
            _check_number(name, item, {**meta, "integer": False})
        if meta.get("interval") and not float(value[1]) - float(value[0]) >= MIN_INTERVAL_WIDTH_M:
            raise ValueError(
                f"{name} must be an interval (low, high) with low < high, at least {MIN_INTERVAL_WIDTH_M} wide "
                f"({meta['unit']}), got {value!r}"
            )
        return
    _check_number(name, value, meta)


def config_table_markdown() -> str:
    """Markdown table of every field: name, default, unit, allowed values (for the docs)."""
    lines = ["| field | default | unit | allowed |", "|---|---|---|---|"]
    for spec in dataclasses.fields(ScenarioConfig):
        meta = spec.metadata
        if meta.get("boolean"):
            allowed = "`True`, `False`"
        elif "choices" in meta:
            allowed = ", ".join(f"`{c}`" for c in meta["choices"])
        elif meta.get("interval"):
            allowed = f"(low, high) in {_range_text(meta.get('low'), meta.get('high'))}, low < high, >= 1e-3 wide"
        elif meta.get("vector"):
            allowed = f"(x, y, z) in {_range_text(meta.get('low'), meta.get('high'))}"
            allowed += " or None" if meta.get("optional") else ""
        else:
            allowed = _range_text(meta.get("low"), meta.get("high"), meta.get("zero_allowed", False))
            allowed += " integer" if meta.get("integer") else ""
            allowed += ", odd" if meta.get("odd") else ""
        lines.append(f"| `{spec.name}` | `{spec.default!r}` | {meta['unit']} | {allowed} |")
    return "\n".join(lines) + "\n"
