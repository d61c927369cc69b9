"""Figures of the main job: learning curve and top-view UAV trajectories (matplotlib imported inside).

Both functions take plain arrays and dicts, write a PNG and return its path; they work headless
(the Agg backend is selected when no display is set).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def _pyplot() -> Any:
    import matplotlib

    if not os.environ.get("DISPLAY") and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def moving_average(values: Sequence[float] | np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` values (same length as ``values``)."""
    data = np.asarray(values, dtype=float)
    cumulative = np.concatenate([[0.0], np.cumsum(data)])
    stop = np.arange(1, data.size + 1)
    start = np.maximum(stop - max(int(window), 1), 0)
    return (cumulative[stop] - cumulative[start]) / (stop - start)


def plot_learning_curve(
    episodes: Mapping[str, Sequence[float]],
    path: str | Path,
    evaluations: Mapping[str, Sequence[float]] | None = None,
    baselines: Mapping[str, Mapping[str, float]] | None = None,
    window: int = 5,
    title: str = "HMCD training",
) -> Path:
    """Episode reward and mean sum rate against training timesteps.

    :param episodes: columns of the training episodes: ``timesteps``, ``episode_reward``, ``rate_mbps``
        (as in the run's ``episodes.csv``).
    :param path: PNG to write.
    :param evaluations: ``timesteps`` and ``mean_reward`` of the ``EvalCallback`` evaluations (optional).
    :param baselines: label -> ``{"episode_reward": ..., "rate_mbps": ...}`` drawn as horizontal lines.
    :param window: episodes in the moving average.
    :param title: figure title.
    :return: the written path.
    """
    plt = _pyplot()
    steps = np.asarray(episodes["timesteps"], dtype=float)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    panels = [("episode_reward", "episode reward (team, eq. 21)"), ("rate_mbps", "mean sum rate (Mbit/s)")]
    for axis, (key, label) in zip(axes, panels):
        values = np.asarray(episodes[key], dtype=float)
        axis.plot(steps, values, color="tab:blue", alpha=0.3, lw=1, label="HMCD, each episode")
        axis.plot(steps, moving_average(values, window), color="tab:blue", lw=2, label=f"HMCD, mean of {window}")
        if key == "episode_reward" and evaluations is not None and len(evaluations["timesteps"]):
            axis.plot(evaluations["timesteps"], evaluations["mean_reward"], "o-", color="tab:green",
                      label="HMCD, evaluation (deterministic)")  # fmt: skip
        for (name, values_by_key), colour in zip((baselines or {}).items(), ["tab:red", "tab:orange", "tab:gray"]):
            if key in values_by_key:
                axis.axhline(values_by_key[key], color=colour, ls="--", label=name)
        axis.set_xlabel("training timesteps (slots)")
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    fig.suptitle(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_trajectories(
    trajectories: Mapping[str, np.ndarray],
    path: str | Path,
    area_x: tuple[float, float],
    area_y: tuple[float, float],
    ris_xy: tuple[float, float],
    users: Mapping[str, np.ndarray] | None = None,
    title: str = "UAV trajectories, top view",
) -> Path:
    """Top view (x-y) of the UAV swarm's flight, one panel per policy.

    :param trajectories: label -> UAV positions ``(T + 1, N, 3)`` in m (start included).
    :param path: PNG to write.
    :param area_x: flight area x range (m).
    :param area_y: flight area y range (m).
    :param ris_xy: STAR-RIS centre (x, y) in m.
    :param users: label -> user positions ``(T + 1, 2, 2)`` (user K then J, x-y in m), drawn faintly.
    :param title: figure title.
    :return: the written path.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(trajectories), figsize=(4.5 * len(trajectories), 6.5), squeeze=False,
                             constrained_layout=True)  # fmt: skip
    for axis, (label, positions) in zip(axes[0], trajectories.items()):
        positions = np.asarray(positions, dtype=float)
        axis.add_patch(plt.Rectangle((area_x[0], area_y[0]), area_x[1] - area_x[0], area_y[1] - area_y[0],
                                     fill=False, ls="--", color="gray", label="flight area"))  # fmt: skip
        colours = plt.cm.viridis(np.linspace(0, 1, positions.shape[1]))
        for m in range(positions.shape[1]):
            axis.plot(positions[:, m, 0], positions[:, m, 1], color=colours[m], lw=1.2)
            axis.plot(*positions[0, m, :2], "o", color=colours[m], ms=4)
            axis.plot(*positions[-1, m, :2], "s", color=colours[m], ms=5)
        if users is not None and label in users:
            track = np.asarray(users[label], dtype=float)
            for u, name in enumerate(("user K (reflected)", "user J (transmitted)")):
                axis.plot(track[:, u, 0], track[:, u, 1], ":", color="tab:red" if u == 0 else "tab:purple",
                          lw=1, label=name)  # fmt: skip
        axis.plot(*ris_xy, marker="*", color="black", ms=14, ls="none", label="STAR-RIS")
        points = [positions[..., :2].reshape(-1, 2), np.array([ris_xy, (area_x[0], area_y[0]), (area_x[1], area_y[1])])]
        if users is not None and label in users:
            points.append(np.asarray(users[label], dtype=float)[..., :2].reshape(-1, 2))
        low, high = np.min(np.concatenate(points), axis=0) - 10.0, np.max(np.concatenate(points), axis=0) + 10.0
        axis.set_xlim(low[0], high[0])
        axis.set_ylim(low[1], high[1])
        axis.set_title(f"{label}: circles start, squares end")
        axis.set_xlabel("x (m)")
        axis.set_ylabel("y (m)")
        axis.set_aspect("equal")
        axis.grid(alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    fig.suptitle(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
