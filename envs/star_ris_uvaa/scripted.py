"""Scripted reference policies: the yardsticks a learner must beat to have learned anything.

They know the scenario's geometry (flight box, STAR-RIS position, speed bounds) and act on the
centralised env's normalised observation with the ``predict`` interface of Stable-Baselines3 models,
so every evaluation loop that runs a trained model or ``RandomAgent`` runs them unchanged:

- :class:`HoverPolicy` (``"hover"``): every UAV at full excitation ``I_m = 1``, no motion.
- :class:`TowardRisPolicy` (``"toward_ris"``): full excitation; each UAV flies straight to its slot of a
  line formation on the face of the flight box nearest the STAR-RIS, at the lowest altitude, at the
  maximum-range speed ``v_mr`` (least propulsion energy per metre, eq. 14) and climbing or descending
  at most ``max_vertical_speed_mps``; it lands on its slot exactly (no overshoot, so it never leaves
  the box) and hovers there. Slots are assigned by the UAVs' order along the formation axis, so that
  straight paths do not cross.
- :class:`~star_ris_uvaa.scripted_family.BestScriptedPolicy` (``"best_scripted"``): the strongest member
  found of the parametrised family :class:`~star_ris_uvaa.scripted_family.FormationPolicy` (a compact line
  formation whose axis keeps every UAV in phase toward the STAR-RIS and both observed users), at the
  parameters searched for the scenario on the tuning episodes (docs/references.md).

``SCRIPTED_POLICIES`` maps the names to the classes; :func:`make_scripted_policy` builds one for an env.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .config import ScenarioConfig
from .scripted_base import ScriptedPolicy
from .scripted_family import BestScriptedPolicy, FormationPolicy

#: Distance (m) from its formation slot under which a UAV counts as arrived and hovers.
ARRIVED_M = 0.01
#: How :class:`TowardRisPolicy` holds its formation once arrived.
HOLD_MODES = ("hover", "shuttle")

__all__ = [
    "SCRIPTED_POLICIES",
    "BestScriptedPolicy",
    "FormationPolicy",
    "HoverPolicy",
    "ScriptedPolicy",
    "TowardRisPolicy",
    "make_scripted_policy",
]


class HoverPolicy(ScriptedPolicy):
    """Every UAV at full excitation, hovering where it started."""

    name = "hover"

    def physical_actions(self, positions: np.ndarray) -> np.ndarray:
        actions = np.zeros((self.n_uavs, 4))
        actions[:, 0] = 1.0
        actions[:, 1] = self.config.min_horizontal_speed_mps
        return actions


class TowardRisPolicy(ScriptedPolicy):
    """Full excitation; fly to a line formation on the box face nearest the STAR-RIS, then hover.

    :param config: the scenario.
    :param spacing_m: distance between neighbouring formation slots (m); clipped so that the formation
        fits the box. Several wavelengths, so that the array's normalising integral is that of
        independent elements.
    :param margin_m: distance kept from the box's faces (m), so that rounding never flags a UAV outside.
    :param cruise_speed_mps: horizontal cruise speed (m/s); ``None`` is the maximum-endurance speed ``v_me``
        (on the default scenario it spends less energy per episode than the maximum-range speed ``v_mr``,
        whose lower energy per metre does not pay on paths of a few tens of metres).
    :param anchor_m: centre ``(x, y, z)`` of the formation (m); ``None`` is the point of the box nearest the
        STAR-RIS at the lowest altitude. Any other point makes the policy a probe of the reward landscape
        (``python -m experiments landscape``); it is clipped into the box less ``margin_m``.
    :param hold: how the formation holds its place once every UAV has arrived: ``"hover"`` or ``"shuttle"``
        (all UAVs together fly one slot at the cruise speed along x, towards the box centre, and back, so
        that they spend the cruise speed's propulsion power instead of the hover power of eq. 14).
    """

    name = "toward_ris"

    def __init__(
        self,
        config: ScenarioConfig,
        spacing_m: float = 2.0,
        margin_m: float = 1.0,
        cruise_speed_mps: float | None = None,
        anchor_m: tuple[float, float, float] | None = None,
        hold: str = "hover",
    ) -> None:
        super().__init__(config)
        if hold not in HOLD_MODES:
            raise ValueError(f"hold must be one of {list(HOLD_MODES)}, got {hold!r}")
        self.hold = hold
        if not spacing_m > 0.0 or not margin_m >= 0.0:
            raise ValueError(f"spacing_m must be > 0 and margin_m >= 0, got {spacing_m} and {margin_m}")
        scn = self.scenario
        low, high = scn.area_low + margin_m, scn.area_high - margin_m
        if np.any(low > high):
            raise ValueError(f"margin_m={margin_m} leaves no room inside the flight box")
        cruise = scn.max_endurance_speed if cruise_speed_mps is None else float(cruise_speed_mps)
        self.cruise_speed = float(np.clip(cruise, config.min_horizontal_speed_mps, config.max_horizontal_speed_mps))
        if anchor_m is None:
            anchor = np.clip(scn.ris_center, low, high)  # the point of the box nearest the STAR-RIS
            anchor[2] = low[2]  # lowest altitude: shortest paths to the STAR-RIS and to both users
        else:
            anchor = np.asarray(anchor_m, dtype=float)
            if anchor.shape != (3,) or not np.all(np.isfinite(anchor)):
                raise ValueError(f"anchor_m must be three finite coordinates (m), got {anchor_m!r}")
            anchor = np.clip(anchor, low, high)
        # Formation along x (the STAR-RIS's column axis), centred on the anchor as far as the box allows.
        width = min(spacing_m * (self.n_uavs - 1), high[0] - low[0])
        offsets = np.linspace(-width / 2, width / 2, self.n_uavs) if self.n_uavs > 1 else np.zeros(1)
        centre_x = np.clip(anchor[0], low[0] + width / 2, high[0] - width / 2)
        self.slots = np.tile(anchor, (self.n_uavs, 1))
        self.slots[:, 0] = centre_x + offsets
        self._shuttle_heading = 0.0 if centre_x <= (scn.area_low[0] + scn.area_high[0]) / 2 else np.pi

    def physical_actions(self, positions: np.ndarray) -> np.ndarray:
        config = self.config
        targets = np.empty_like(self.slots)
        targets[np.argsort(positions[:, 0], kind="stable")] = self.slots
        to_target = targets - positions
        dt = config.slot_s
        horizontal = np.hypot(to_target[:, 0], to_target[:, 1])
        actions = np.empty((self.n_uavs, 4))
        actions[:, 0] = 1.0
        # Within ARRIVED_M of its slot a UAV hovers: the float32 observation only locates it to a few micrometres.
        horizontal = np.where(horizontal < ARRIVED_M, 0.0, horizontal)
        vertical = np.where(np.abs(to_target[:, 2]) < ARRIVED_M, 0.0, to_target[:, 2])
        actions[:, 1] = np.maximum(np.minimum(self.cruise_speed, horizontal / dt), config.min_horizontal_speed_mps)
        actions[:, 2] = np.arctan2(to_target[:, 1], to_target[:, 0])
        actions[:, 3] = np.clip(vertical / dt, -config.max_vertical_speed_mps, config.max_vertical_speed_mps)
        if self.hold == "shuttle" and not np.any(horizontal) and not np.any(vertical):
            # All on their slots: out for one slot together (keeping the x order), and back by the rule above.
            actions[:, 1] = self.cruise_speed
            actions[:, 2] = self._shuttle_heading
        return actions


SCRIPTED_POLICIES: dict[str, type[ScriptedPolicy]] = {
    cls.name: cls for cls in (HoverPolicy, TowardRisPolicy, BestScriptedPolicy)
}


def make_scripted_policy(name: str, env: Any, **kwargs: Any) -> ScriptedPolicy:
    """A scripted policy by name for an env of this package (or a wrapper of one), or a :class:`ScenarioConfig`.

    :param name: one of :data:`SCRIPTED_POLICIES`.
    :param env: the env (its ``config`` attribute is read through ``unwrapped``) or the config itself.
    :param kwargs: further keywords of the policy's class.
    """
    if name not in SCRIPTED_POLICIES:
        raise ValueError(f"unknown scripted policy {name!r}; choose one of {sorted(SCRIPTED_POLICIES)}")
    config = env if isinstance(env, ScenarioConfig) else getattr(getattr(env, "unwrapped", env), "config", None)
    if not isinstance(config, ScenarioConfig):
        raise ValueError(f"make_scripted_policy needs an env of star_ris_uvaa or a ScenarioConfig, got {env!r}")
    return SCRIPTED_POLICIES[name](config, **kwargs)
