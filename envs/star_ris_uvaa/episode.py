"""The saved-episode format: what one episode did, slot by slot, in one ``.npz`` file.

An :class:`Episode` holds the scene (:class:`SceneGeometry`: flight box, user regions, STAR-RIS) and
per-slot arrays; row 0 of the position arrays is the state after ``reset``, row ``t`` the state after
slot ``t``:

=====================  ==================  ======  ==================================================
key                    shape               unit    content
=====================  ==================  ======  ==================================================
``uav_positions``      ``(T + 1, N, 3)``   m       UAV positions
``user_positions``     ``(T + 1, 2, 2)``   m       (x, y) of user K then user J
``rate_bps``           ``(T,)``            bit/s   sum rate of the slot
``rate_k_bps``         ``(T,)``            bit/s   user K's rate (reflected side)
``rate_j_bps``         ``(T,)``            bit/s   user J's rate (transmitted side)
``energy_j``           ``(T, N)``          J       each UAV's propulsion energy of the slot
``reflection_split``   ``(T,)``            -       mean STAR-RIS energy split ``a^R`` (``a^T = 1 - a^R``)
``rewards``            ``(T, N)``          -       per-UAV rewards of eq. 21
``excitation``         ``(T, N)``          -       excitation weights ``I_m`` (NaN where not recorded)
``qos_met``            ``(T,)``            bool    both users above their QoS rate
=====================  ==================  ======  ==================================================

The file also stores ``format_version``, the geometry and free ``metadata`` (JSON: label, seed, the
scenario's fields, ...). :class:`EpisodeRecorder` builds one from the envs' ``info`` dicts (any loop
that steps ``StarRisUvaa-v0`` or the ``ParallelEnv``); :class:`RecordEpisode` is a Gymnasium wrapper
that saves every finished episode. ``python -m star_ris_uvaa.view FILE`` turns a file into an HTML page.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from .physics.constants import GRAVITY_MPS2

__all__ = ["FORMAT_VERSION", "Episode", "EpisodeRecorder", "RecordEpisode", "SceneGeometry", "load_episode"]

FORMAT_VERSION = 1
_SLOT_ARRAYS = ("rate_bps", "rate_k_bps", "rate_j_bps", "energy_j", "reflection_split", "rewards", "excitation")


@dataclass(frozen=True)
class SceneGeometry:
    """The static scene of a scenario (m): what a frame or a 3D view draws besides the moving parts.

    :param area_low: flight box corner ``(x, y, z)`` with the smallest coordinates.
    :param area_high: the opposite corner.
    :param user_regions: ``[[x_lo, y_lo], [x_hi, y_hi]]`` for user K then user J, shape ``(2, 2, 2)``.
    :param ris_center: STAR-RIS centre ``(x, y, z)``; it lies in the plane ``y = ris_center[1]``.
    :param ris_size: STAR-RIS width along x and height along z.
    :param slot_s: slot length (s).
    :param horizon: slots per episode.
    """

    area_low: tuple[float, float, float]
    area_high: tuple[float, float, float]
    user_regions: tuple[tuple[tuple[float, float], tuple[float, float]], ...]
    ris_center: tuple[float, float, float]
    ris_size: tuple[float, float]
    slot_s: float
    horizon: int

    @classmethod
    def from_config(cls, config: Any) -> SceneGeometry:
        """The geometry of a :class:`~star_ris_uvaa.config.ScenarioConfig`."""
        regions = []
        for side in ("k", "j"):
            xs, ys = getattr(config, f"user_{side}_area_x_m"), getattr(config, f"user_{side}_area_y_m")
            regions.append(((float(xs[0]), float(ys[0])), (float(xs[1]), float(ys[1]))))
        spacing = config.ris_spacing_wavelengths * config.wavelength_m
        return cls(
            area_low=(config.uav_area_x_m[0], config.uav_area_y_m[0], config.uav_altitude_m[0]),
            area_high=(config.uav_area_x_m[1], config.uav_area_y_m[1], config.uav_altitude_m[1]),
            user_regions=tuple(regions),
            ris_center=tuple(float(c) for c in config.ris_center_m),  # type: ignore[arg-type]
            ris_size=(config.ris_cols * spacing, config.ris_rows * spacing),
            slot_s=float(config.slot_s),
            horizon=int(config.horizon),
        )

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> SceneGeometry:
        regions = tuple(tuple(tuple(float(v) for v in corner) for corner in region) for region in data["user_regions"])
        return cls(
            area_low=tuple(float(v) for v in data["area_low"]),  # type: ignore[arg-type]
            area_high=tuple(float(v) for v in data["area_high"]),  # type: ignore[arg-type]
            user_regions=regions,  # type: ignore[arg-type]
            ris_center=tuple(float(v) for v in data["ris_center"]),  # type: ignore[arg-type]
            ris_size=tuple(float(v) for v in data["ris_size"]),  # type: ignore[arg-type]
            slot_s=float(data["slot_s"]),
            horizon=int(data["horizon"]),
        )


@dataclass
class Episode:
    """One episode, slot by slot (shapes and units in the module docstring)."""

    geometry: SceneGeometry
    uav_positions: np.ndarray
    user_positions: np.ndarray
    rate_bps: np.ndarray
    rate_k_bps: np.ndarray
    rate_j_bps: np.ndarray
    energy_j: np.ndarray
    reflection_split: np.ndarray
    rewards: np.ndarray
    excitation: np.ndarray
    qos_met: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.uav_positions = np.asarray(self.uav_positions, dtype=float)
        self.user_positions = np.asarray(self.user_positions, dtype=float)
        self.qos_met = np.asarray(self.qos_met, dtype=bool)
        for name in _SLOT_ARRAYS:
            setattr(self, name, np.asarray(getattr(self, name), dtype=float))
        if self.uav_positions.ndim != 3 or self.uav_positions.shape[2] != 3:
            raise ValueError(f"uav_positions must have shape (T + 1, N, 3), got {self.uav_positions.shape}")
        t, n = self.n_slots, self.n_uavs
        expected = {
            "user_positions": (t + 1, 2, 2),
            "rate_bps": (t,),
            "rate_k_bps": (t,),
            "rate_j_bps": (t,),
            "energy_j": (t, n),
            "reflection_split": (t,),
            "rewards": (t, n),
            "excitation": (t, n),
            "qos_met": (t,),
        }
        for name, shape in expected.items():
            if getattr(self, name).shape != shape:
                raise ValueError(
                    f"{name} must have shape {shape} for {t} slots and {n} UAVs, got {getattr(self, name).shape}"
                )

    @property
    def n_slots(self) -> int:
        """Slots played (``T``)."""
        return int(self.uav_positions.shape[0]) - 1

    @property
    def n_uavs(self) -> int:
        return int(self.uav_positions.shape[1])

    def energy_terms(self) -> dict[str, np.ndarray] | None:
        """Eq. 15's three terms of every UAV and slot, from the recorded positions, shape ``(T, N)`` each (J).

        ``potential`` is ``m g (z - z_prev)``, ``kinetic`` is ``m (vbar^2 - vbar_prev^2) / 2`` with ``vbar`` the
        3D speed of the slot's displacement (0 before the first slot), and ``propulsion`` (``P(v) dl``) is
        ``energy_j`` less the two. The first two are negative where a UAV descends or slows down; a slot whose
        sum of them outweighs ``P(v) dl`` has a negative energy. None without the scenario's
        ``uav_mass_kg`` and ``slot_s`` in ``metadata["config"]``.
        """
        config = self.metadata.get("config") or {}
        if "uav_mass_kg" not in config:
            return None
        mass, dt = float(config["uav_mass_kg"]), float(self.geometry.slot_s)
        moved = np.diff(self.uav_positions, axis=0)
        speed = np.linalg.norm(moved, axis=2) / dt
        previous = np.vstack([np.zeros((1, self.n_uavs)), speed[:-1]])
        kinetic = 0.5 * mass * (speed**2 - previous**2)
        potential = mass * GRAVITY_MPS2 * moved[:, :, 2]
        return {"propulsion": self.energy_j - kinetic - potential, "kinetic": kinetic, "potential": potential}

    def save(self, path: str | Path) -> Path:
        """Write the episode to ``path`` (``.npz`` is appended when missing); returns the path written."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        header = {"format_version": FORMAT_VERSION, "geometry": self.geometry.to_json(), "metadata": self.metadata}
        arrays = {name: getattr(self, name) for name in (*_SLOT_ARRAYS, "uav_positions", "user_positions", "qos_met")}
        np.savez_compressed(path, header=np.array(json.dumps(header, default=_json_default)), **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Episode:
        """Read a file written by :meth:`save` (no pickles are loaded)."""
        with np.load(Path(path), allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            version = header.get("format_version")
            if version != FORMAT_VERSION:
                raise ValueError(f"{path}: episode format version {version!r}, this reader knows {FORMAT_VERSION}")
            arrays = {name: data[name] for name in data.files if name != "header"}
        return cls(geometry=SceneGeometry.from_json(header["geometry"]), metadata=header["metadata"], **arrays)


def load_episode(path: str | Path) -> Episode:
    """:meth:`Episode.load`."""
    return Episode.load(path)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot store {type(value).__name__} in an episode's metadata")


class EpisodeRecorder:
    """Collects one episode from the envs' ``info`` dicts.

    :param config: the scenario (its geometry and fields go into the file).
    :param metadata: extra JSON-able entries of the file (label, seed, policy, ...).
    """

    def __init__(self, config: Any, **metadata: Any) -> None:
        self.config = config
        self.metadata = {"config": dataclasses.asdict(config), **metadata}
        self._positions: list[tuple[np.ndarray, np.ndarray]] = []
        self._slots: list[dict[str, Any]] = []

    def reset(self, info: dict[str, Any]) -> None:
        """Start over from a ``reset`` info (``uav_positions``, ``user_positions``)."""
        self._positions = [
            (np.array(info["uav_positions"], dtype=float), np.array(info["user_positions"], dtype=float))
        ]
        self._slots = []

    def step(self, info: dict[str, Any], excitation: np.ndarray | None = None) -> None:
        """Add one slot's ``info`` and, where known, the UAVs' excitation weights ``(N,)``."""
        if not self._positions:
            raise RuntimeError("EpisodeRecorder.step() before reset()")
        self._positions.append((np.array(info["uav_positions"], dtype=float), np.array(info["user_positions"])))
        n = self._positions[0][0].shape[0]
        weights = np.full(n, np.nan) if excitation is None else np.clip(np.asarray(excitation, dtype=float), 0.0, 1.0)
        self._slots.append(
            {
                "rate_bps": info["rate_bps"],
                "rate_k_bps": info["rate_k_bps"],
                "rate_j_bps": info["rate_j_bps"],
                "energy_j": np.asarray(info["energy_j"], dtype=float),
                "reflection_split": info["ris_reflection_split_mean"],
                "rewards": np.asarray(info["agent_rewards"], dtype=float),
                "excitation": weights,
                "qos_met": bool(info["qos_met"]),
            }
        )

    def __len__(self) -> int:
        return len(self._slots)

    def episode(self, **metadata: Any) -> Episode:
        """The episode so far (``metadata`` is added to the recorder's)."""
        if not self._positions:
            raise RuntimeError("EpisodeRecorder.episode() before reset()")
        n = self._positions[0][0].shape[0]
        columns: dict[str, Any] = {}
        for name in (*_SLOT_ARRAYS, "qos_met"):
            values = [slot[name] for slot in self._slots]
            width = (n,) if name in ("energy_j", "rewards", "excitation") else ()
            columns[name] = np.array(values) if values else np.zeros((0, *width))
        return Episode(
            geometry=SceneGeometry.from_config(self.config),
            uav_positions=np.stack([p[0] for p in self._positions]),
            user_positions=np.stack([p[1] for p in self._positions]),
            metadata={**self.metadata, **metadata},
            **columns,
        )

    def save(self, path: str | Path, **metadata: Any) -> Path:
        """:meth:`episode` written to ``path``."""
        return self.episode(**metadata).save(path)


class RecordEpisode(gymnasium.Wrapper):
    """Saves every finished episode of ``StarRisUvaa-v0`` as ``<folder>/<prefix>_<index>.npz``.

    :param env: the centralised env (or a wrapper of it).
    :param folder: where the files go (created).
    :param prefix: file name prefix.
    :param metadata: extra entries of every file.
    """

    def __init__(self, env: gymnasium.Env, folder: str | Path, prefix: str = "episode", **metadata: Any) -> None:
        super().__init__(env)
        self.folder, self.prefix = Path(folder), prefix
        self.recorder = EpisodeRecorder(env.unwrapped.config, **metadata)  # type: ignore[attr-defined]
        self.saved: list[Path] = []
        self._seed: int | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        self._seed = seed
        self.recorder.reset(info)
        return observation, info

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        # Before the step: in a residual frame the physical action depends on the slot's observation.
        excitation = self.env.unwrapped.to_physical(action)[:, 0]  # type: ignore[attr-defined]
        observation, reward, terminated, truncated, info = self.env.step(action)
        self.recorder.step(info, excitation)
        if terminated or truncated:
            path = self.folder / f"{self.prefix}_{len(self.saved):04d}.npz"
            self.saved.append(self.recorder.save(path, seed=self._seed))
        return observation, reward, terminated, truncated, info
