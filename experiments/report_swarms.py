"""Where the swarms went, from the recorded evaluation episodes of the result files: the top view of each
policy's first episode (:func:`trajectories`) and whether the swarms approach the STAR-RIS and hold there
(:func:`approach`: a figure and a table for ``docs/results.md``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

import star_ris_uvaa
from experiments import claims, stats
from experiments.algorithms import UNTRAINED
from experiments.plotting import plot_convergence, plot_trajectories
from star_ris_uvaa.physics.geometry import close_pairs, pairwise_distances


def trajectories(name: str, configs: Sequence[claims.Config], folder: Path) -> Path | None:
    """Top view of the recorded evaluation episode (``tracks``) of each learner's lowest seed and of
    ``toward_ris``: where each swarm flies, redrawn from the result files."""
    tracks, users = {}, {}
    env_kwargs: dict[str, Any] = {}
    episode_seeds = set()
    for config in configs:
        if config.algo in UNTRAINED and config.algo != "toward_ris":
            continue
        first = min(config.results, key=lambda result: int(result["spec"]["seed"]))
        recorded = first.get("tracks") or {}
        if "uav_positions" in recorded:
            label = f"{config.label} (seed {first['spec']['seed']})"
            tracks[label] = np.asarray(recorded["uav_positions"], dtype=float)
            users[label] = np.asarray(recorded["user_positions"], dtype=float)
            env_kwargs = dict(first["spec"]["env_kwargs"])
            episode_seeds.add(int(recorded["seed"]))
    if not tracks:
        return None
    scenario = star_ris_uvaa.ScenarioConfig.from_kwargs(**env_kwargs)
    return plot_trajectories(
        tracks,
        folder / f"{name}_trajectories.png",
        scenario.uav_area_x_m,
        scenario.uav_area_y_m,
        scenario.ris_center_m[:2],
        users,
        title=f"{name}: each policy's first evaluation episode (env seed {', '.join(map(str, sorted(episode_seeds)))})",
    )


#: Slots at the end of the recorded episode over which the swarm's speed is averaged ("holding" or not).
LAST_SLOTS = 20
#: A UAV this close to a face of the flight box is "on" it (``toward_ris`` holds 1 m inside).
FACE_TOLERANCE_M = 2.0


def _tracked(configs: Sequence[claims.Config]) -> list[tuple[claims.Config, list[np.ndarray]]]:
    """Each learner's and scripted reference's recorded evaluation tracks, ``(slots + 1, N, 3)`` m per seed."""
    found = []
    for config in configs:
        if config.algo == "random":
            continue
        tracks = [np.asarray(r["tracks"]["uav_positions"], dtype=float) for r in config.results if r.get("tracks")]
        if tracks:
            found.append((config, tracks))
    return found


def _drift_mps(window: np.ndarray, slot_s: float) -> float:
    """The mean UAV displacement from the first to the last slot of ``window`` ``(slots + 1, N, 3)`` m, per
    second (m/s): the speed of a swarm's net travel, zero for one that holds its place."""
    return float(np.linalg.norm(window[-1] - window[0], axis=-1).mean() / ((len(window) - 1) * slot_s))


def _closest_pair_m(positions: np.ndarray) -> float:
    """The smallest distance between two UAVs (m) of ``positions`` ``(N, 3)`` m (inf for one UAV)."""
    gaps = pairwise_distances(positions)
    return float(np.min(gaps[np.triu_indices(len(positions), k=1)], initial=np.inf))


def _close_pairs_on_edges(
    track: np.ndarray, low: np.ndarray, high: np.ndarray, min_separation_m: float
) -> tuple[int, int]:
    """Over a recorded episode ``track`` ``(slots + 1, N, 3)`` m, the (slot, pair) cases of two UAVs closer
    than ``min_separation_m`` (eq. 17f broken), and how many of them have both UAVs on an edge of the box
    ``[low, high]`` (two or more coordinates on its faces: pressed into two faces by the geofence)."""
    close = np.array([close_pairs(positions, min_separation_m) for positions in track])  # (slots + 1, N, N)
    slot, first, second = np.nonzero(np.triu(close, k=1))
    on_faces = (np.isclose(track, low, atol=1e-2) | np.isclose(track, high, atol=1e-2)).sum(axis=-1)  # (slots + 1, N)
    on_edge = (on_faces[slot, first] >= 2) & (on_faces[slot, second] >= 2)
    return len(slot), int(on_edge.sum())


def approach(name: str, configs: Sequence[claims.Config], folder: Path) -> tuple[Path | None, list[str]]:
    """Whether the swarms approach the STAR-RIS and hold there, from the recorded evaluation episodes: the
    mean UAV distance to the STAR-RIS per slot (``<name>_approach.png``, 95 % CI over seeds) and a table of
    the distance at the start and end, the flown speed and the net drift (displacement over time) over the
    last :data:`LAST_SLOTS` slots, the UAVs that end on the flight box's faces toward the STAR-RIS (within
    2 m), the closest pair at the end, the evaluation's collisions (eq. 17f) per episode, and the close pairs
    of the recorded episodes (summed over seeds), with those whose UAVs both sit on an edge of the box
    (pressed into two faces, where the geofence lines them up). A swarm that
    holds a formation drifts little; a flown speed well above the drift is a zig-zag or a slide along the
    geofence, which the rotary-wing model pays less for than hovering (eqs. 14-15 have no acceleration term)."""
    tracked = _tracked(configs)
    if not tracked:
        return None, []
    scenario = star_ris_uvaa.ScenarioConfig.from_kwargs(**tracked[0][0].results[0]["spec"]["env_kwargs"])
    ris = np.asarray(scenario.ris_center_m, dtype=float)
    bounds = np.array([scenario.uav_area_x_m, scenario.uav_area_y_m])  # (2, 2): x and y, (low, high)
    low, high = np.array([*bounds, scenario.uav_altitude_m]).T  # (3,) each: the box's corners (m)
    faces = [
        (axis, float(np.clip(ris[axis], *bounds[axis])))
        for axis in (0, 1)
        if not bounds[axis, 0] <= ris[axis] <= bounds[axis, 1]
    ]
    curves: dict[str, dict[str, Any]] = {}
    lines = [
        f"| configuration | seeds | distance to the STAR-RIS, start -> end (m) | last {LAST_SLOTS} slots: speed "
        "flown / net drift (m/s) | UAVs ending on the face toward the STAR-RIS | closest pair at the end (m) | "
        "collisions per evaluation episode | close pairs in the recorded episode (both on an edge of the box) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for config, tracks in tracked:
        distance = np.array([np.linalg.norm(t - ris, axis=-1).mean(axis=1) for t in tracks])  # (seeds, slots + 1)
        curves[config.label] = {"x": list(range(distance.shape[1])), **stats.curve_band(distance, reps=1000)}
        speed = [
            np.linalg.norm(np.diff(t[-LAST_SLOTS - 1 :], axis=0), axis=-1).mean() / scenario.slot_s for t in tracks
        ]
        drift = [_drift_mps(t[-LAST_SLOTS - 1 :], scenario.slot_s) for t in tracks]
        closest = [_closest_pair_m(t[-1]) for t in tracks]
        close = np.sum([_close_pairs_on_edges(t, low, high, scenario.min_separation_m) for t in tracks], axis=0)
        on_face = [
            sum(np.any([np.abs(t[-1, :, axis] - at) <= FACE_TOLERANCE_M for axis, at in faces], axis=0)) for t in tracks
        ]
        lines.append(
            f"| {config.label} | {len(tracks)} | {distance[:, 0].mean():.1f} -> {distance[:, -1].mean():.1f} | "
            f"{np.mean(speed):.1f} / {np.mean(drift):.1f} | {np.mean(on_face):.1f} of {tracks[0].shape[1]} | "
            f"{np.mean(closest):.1f} | {np.mean(config.scores('collisions')):.1f} | {close[0]} ({close[1]}) |"
        )
    path = plot_convergence(
        curves,
        folder / f"{name}_approach.png",
        xlabel="slot of the recorded evaluation episode (env seed 100000)",
        ylabel="mean UAV distance to the STAR-RIS (m; 95% CI over seeds)",
        title=f"{name}: does the swarm approach the STAR-RIS and hold there?",
    )
    return path, lines
