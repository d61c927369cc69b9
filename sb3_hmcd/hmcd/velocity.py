"""Adaptive velocity transition of HMCD (paper Sec. V-C-3, eq. 29).

During training rollouts the speed each UAV flies is

    v_tilde_m = clip(zeta * v_m + (1 - zeta) * v_b, v_min, v_max),   v_b ~ N(v_me, sigma_b^2),

where ``v_m`` is the policy's speed, ``v_me`` the maximum-endurance speed of the propulsion model and
``zeta`` the training progress in [0, 1]. The blended action is what the UAV executes and what the
replay buffer stores (Algorithm 2, lines 6 and 10).

Two action frames are supported: ``"polar"`` (the speed is one normalised component, mapped affinely onto
``[v_min, v_max]``) and ``"cartesian"`` (two components ``a = (a_x, a_y)`` whose length ``r`` flies the speed
``v_max r^p``, ``p`` the frame's ``exponent``, 1 when linear; the blend changes the length of that vector and
keeps its direction).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

__all__ = ["FRAMES", "VelocityGuidance", "blend_velocity"]

#: Action frames of the horizontal velocity.
FRAMES = ("polar", "cartesian")


@dataclass(frozen=True)
class VelocityGuidance:
    """
    Energy-optimal speed guidance for the adaptive velocity transition (paper eq. 29).

    In the ``"polar"`` frame component ``action_index`` of every agent's action block is the horizontal
    speed, mapped from ``u`` in [-1, 1] affinely to ``v = v_min + (u + 1) / 2 (v_max - v_min)``; in the
    ``"cartesian"`` frame components ``action_index`` and ``action_index + 1`` are ``(v_x, v_y) / v_max``.

    :param action_index: Index of the speed (polar) or of ``v_x`` (Cartesian) inside one agent's action block.
    :param v_min: Lowest speed (m/s), reached at ``u = -1``.
    :param v_max: Highest speed (m/s), reached at ``u = +1``.
    :param v_me: Maximum-endurance speed of the energy model (m/s), the mean of the guidance speed.
    :param sigma: Standard deviation ``sigma_b`` of the guidance speed (m/s).
    :param frame: ``"polar"`` or ``"cartesian"``.
    :param exponent: In the ``"cartesian"`` frame, the power ``p`` of the action's length in the speed
        ``v_max r^p`` (1: linear); the ``"polar"`` frame needs 1.
    """

    action_index: int
    v_min: float
    v_max: float
    v_me: float
    sigma: float
    frame: str = "polar"
    exponent: float = 1.0

    @classmethod
    def from_dict(cls, guidance: Mapping[str, Any], agent_action_dim: int) -> VelocityGuidance:
        """
        Validate a ``velocity_guidance`` dictionary (the environment attribute of the same name).

        :param guidance: Mapping with keys ``action_index``, ``v_min``, ``v_max``, ``v_me``, ``sigma``.
        :param agent_action_dim: Size of one agent's action block (bounds ``action_index``).
        :return: The guidance.
        :raises ValueError: On missing keys or values out of range.
        """
        required = {"action_index", "v_min", "v_max", "v_me", "sigma"}
        if not isinstance(guidance, Mapping) or not required <= set(guidance):
            raise ValueError(f"`velocity_guidance` must be a dict with keys {sorted(required)}, got {guidance!r}.")
        index = guidance["action_index"]
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= index < agent_action_dim:
            raise ValueError(
                f"`velocity_guidance['action_index']` must be an integer in [0, {agent_action_dim}), got {index!r}."
            )
        values = {key: float(guidance[key]) for key in ("v_min", "v_max", "v_me", "sigma")}
        if not all(math.isfinite(value) for value in values.values()):
            raise ValueError(f"`velocity_guidance` values must be finite, got {values}.")
        if not values["v_min"] < values["v_max"]:
            raise ValueError(
                f"`velocity_guidance` needs v_min < v_max, got v_min={values['v_min']}, v_max={values['v_max']}."
            )
        if values["sigma"] < 0:
            raise ValueError(f"`velocity_guidance['sigma']` must be >= 0, got {values['sigma']}.")
        frame = guidance.get("frame", "polar")
        if frame not in FRAMES:
            raise ValueError(f"`velocity_guidance['frame']` must be one of {list(FRAMES)}, got {frame!r}.")
        if frame == "cartesian" and not index + 1 < agent_action_dim:
            raise ValueError(
                f"`velocity_guidance['action_index']`={index} leaves no room for v_y in a block of {agent_action_dim}."
            )
        exponent = guidance.get("exponent", 1.0)
        valid = isinstance(exponent, (int, float, np.number)) and not isinstance(exponent, bool)
        if not (valid and math.isfinite(exponent) and exponent >= 1.0) or (frame == "polar" and exponent != 1.0):
            raise ValueError(
                f"`velocity_guidance['exponent']` must be a finite number >= 1 (1 in the polar frame), "
                f"got {exponent!r}."
            )
        return cls(action_index=int(index), frame=str(frame), exponent=float(exponent), **values)

    def to_dict(self) -> dict[str, Any]:
        """The guidance as a plain dictionary (the form saved with a model)."""
        return asdict(self)

    def speed_from_action(self, normalised: np.ndarray) -> np.ndarray:
        """Map normalised speed actions in [-1, 1] to m/s (polar frame)."""
        return self.v_min + (normalised + 1.0) * 0.5 * (self.v_max - self.v_min)

    def speeds(self, blocks: np.ndarray) -> np.ndarray:
        """Horizontal speeds (m/s) of normalised per-agent blocks ``(..., agent_action_dim)``, shape ``(...)``."""
        i = self.action_index
        if self.frame == "cartesian":
            length = np.hypot(blocks[..., i], blocks[..., i + 1])
            return np.clip(self.v_max * length**self.exponent, self.v_min, self.v_max)
        return self.speed_from_action(blocks[..., i])

    def action_from_speed(self, speed: np.ndarray) -> np.ndarray:
        """Map speeds in m/s to normalised actions (the inverse of :meth:`speed_from_action`)."""
        return 2.0 * (speed - self.v_min) / (self.v_max - self.v_min) - 1.0


def blend_velocity(
    scaled_actions: np.ndarray,
    zeta: float,
    guidance: VelocityGuidance,
    n_agents: int,
    agent_action_dim: int,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """
    Apply eq. 29 to a batch of normalised joint actions.

    :param scaled_actions: Joint actions in [-1, 1], shape ``(n_envs, n_agents * agent_action_dim)``,
        agent-major.
    :param zeta: Interpolation factor (training progress) in [0, 1]; 0 flies the guidance speed,
        1 the policy's speed.
    :param guidance: Speed range, energy-optimal speed and guidance noise.
    :param n_agents: Number of agents.
    :param agent_action_dim: Size of one agent's action block.
    :param rng: Generator for ``v_b``; ``None`` uses NumPy's global generator (seeded by
        ``set_random_seed``), as Stable-Baselines3's replay buffers do.
    :return: The blended normalised actions (a new array, same shape and dtype) and the flown speeds
        ``v_tilde`` in m/s, shape ``(n_envs, n_agents)``.
    """
    if not 0.0 <= zeta <= 1.0:
        raise ValueError(f"`zeta` must lie in [0, 1], got {zeta}.")
    actions = np.array(scaled_actions, copy=True)
    blocks = actions.reshape(actions.shape[0], n_agents, agent_action_dim)
    v_policy = guidance.speeds(blocks.astype(np.float64))
    size = v_policy.shape
    noise = rng.standard_normal(size) if rng is not None else np.random.standard_normal(size)  # noqa: NPY002
    v_guide = guidance.v_me + guidance.sigma * noise
    speed = np.clip(zeta * v_policy + (1.0 - zeta) * v_guide, guidance.v_min, guidance.v_max)
    i = guidance.action_index
    if guidance.frame == "cartesian":
        # Same heading, new length; a zero vector has no heading, so it keeps the guidance speed along +x.
        horizontal = blocks[..., i : i + 2].astype(np.float64)
        length = np.hypot(horizontal[..., 0], horizontal[..., 1])
        unit = np.where(length[..., None] > 0, horizontal / np.where(length > 0, length, 1.0)[..., None], [1.0, 0.0])
        blocks[..., i : i + 2] = np.clip(
            unit * ((speed / guidance.v_max) ** (1.0 / guidance.exponent))[..., None], -1.0, 1.0
        )
    else:
        blocks[..., i] = np.clip(guidance.action_from_speed(speed), -1.0, 1.0)
    return actions, speed
