"""Figures of the main job and of the paper's experiments (matplotlib imported inside the functions).

Main job: :func:`plot_learning_curve`, :func:`plot_trajectories` (top view). Paper figures
(:mod:`experiments.paper`, :mod:`experiments.report`): :func:`plot_convergence` (curves with 95 % CI
bands over seeds, Fig. 2), :func:`plot_sweep` (grouped bars with CI error bars against N_M or N_S, Figs.
3-5), :func:`plot_profiles` (rliable performance profiles), :func:`plot_trajectories_3d` (3D and top
view, Fig. 6). Every function takes plain arrays and dicts, writes a PNG and returns its path; they work
headless (the Agg backend is selected when no display is set).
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


def moving_average(values: Sequence[float] | Sequence[Sequence[float]] | np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` values along the last axis (same shape as ``values``).

    A 1-D sequence gives one curve; a 2-D array (e.g. ``(seeds, episodes)``) smooths every row at once.
    """
    data = np.asarray(values, dtype=float)
    zeros = np.zeros((*data.shape[:-1], 1))
    cumulative = np.concatenate([zeros, np.cumsum(data, axis=-1)], axis=-1)
    stop = np.arange(1, data.shape[-1] + 1)
    start = np.maximum(stop - max(int(window), 1), 0)
    return (cumulative[..., stop] - cumulative[..., start]) / (stop - start)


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
            axis.plot(
                evaluations["timesteps"],
                evaluations["mean_reward"],
                "o-",
                color="tab:green",
                label="HMCD, evaluation (deterministic)",
            )
        for (name, values_by_key), colour in zip((baselines or {}).items(), ["tab:red", "tab:orange", "tab:gray"]):
            if key in values_by_key:
                axis.axhline(values_by_key[key], color=colour, ls="--", label=name)
        axis.set_xlabel("training timesteps (slots)")
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    fig.suptitle(title)
    return _save(plt, fig, path)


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
    fig, axes = plt.subplots(
        1, len(trajectories), figsize=(4.5 * len(trajectories), 6.5), squeeze=False, constrained_layout=True
    )
    for axis, (label, positions) in zip(axes[0], trajectories.items()):
        track = users.get(label) if users is not None else None
        _draw_top_view(plt, axis, positions, area_x, area_y, ris_xy, track)
        axis.set_title(f"{label}: circles start, squares end")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    fig.suptitle(title)
    return _save(plt, fig, path)


USER_STYLES = (("user K (reflected)", "tab:red"), ("user J (transmitted)", "tab:purple"))


def _save(plt: Any, fig: Any, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _draw_top_view(
    plt: Any,
    axis: Any,
    positions: np.ndarray,
    area_x: tuple[float, float],
    area_y: tuple[float, float],
    ris_xy: tuple[float, float],
    users: np.ndarray | None,
) -> None:
    """One top-view panel: flight area, UAV tracks (circles start, squares end), user tracks, STAR-RIS."""
    positions = np.asarray(positions, dtype=float)
    axis.add_patch(
        plt.Rectangle(
            (area_x[0], area_y[0]),
            area_x[1] - area_x[0],
            area_y[1] - area_y[0],
            fill=False,
            ls="--",
            color="gray",
            label="flight area",
        )
    )
    colours = plt.cm.viridis(np.linspace(0, 1, positions.shape[1]))
    for m in range(positions.shape[1]):
        axis.plot(positions[:, m, 0], positions[:, m, 1], color=colours[m], lw=1.2)
        axis.plot(*positions[0, m, :2], "o", color=colours[m], ms=4)
        axis.plot(*positions[-1, m, :2], "s", color=colours[m], ms=5)
    points = [positions[..., :2].reshape(-1, 2), np.array([ris_xy, (area_x[0], area_y[0]), (area_x[1], area_y[1])])]
    if users is not None:
        track = np.asarray(users, dtype=float)
        for u, (name, colour) in enumerate(USER_STYLES):
            axis.plot(track[:, u, 0], track[:, u, 1], ":", color=colour, lw=1, label=name)
        points.append(track[..., :2].reshape(-1, 2))
    axis.plot(*ris_xy, marker="*", color="black", ms=14, ls="none", label="STAR-RIS")
    low, high = np.min(np.concatenate(points), axis=0) - 10.0, np.max(np.concatenate(points), axis=0) + 10.0
    axis.set_xlim(low[0], high[0])
    axis.set_ylim(low[1], high[1])
    axis.set_xlabel("x (m)")
    axis.set_ylabel("y (m)")
    axis.set_aspect("equal")
    axis.grid(alpha=0.3)


def _band(values: Mapping[str, Any], mean: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``low`` / ``high`` when given (a CI), else ``mean -+ std`` (``std`` 0 when absent)."""
    if "low" in values and "high" in values:
        return np.asarray(values["low"], dtype=float), np.asarray(values["high"], dtype=float)
    std = np.asarray(values.get("std", 0.0), dtype=float)
    return mean - std, mean + std


COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:gray")


def plot_convergence(
    curves: Mapping[str, Mapping[str, Sequence[float]]],
    path: str | Path,
    baselines: Mapping[str, Mapping[str, float]] | None = None,
    vlines: Mapping[str, float] | None = None,
    colours: Mapping[str, str] | None = None,
    xlabel: str = "training episode",
    ylabel: str = "episode reward (team, eq. 21)",
    title: str = "Convergence",
) -> Path:
    """Curves with a band over seeds, e.g. episode reward against training episodes.

    :param curves: label -> ``{"x": ..., "mean": ..., "low": ..., "high": ...}`` (a CI band, as
        :func:`experiments.stats.curve_band` gives) or ``{"x", "mean", "std"}`` (mean +- std), equal lengths.
    :param path: PNG to write.
    :param baselines: label -> ``{"mean": ..., "std": ...}`` drawn as a dashed line with a band
        (e.g. the Random policy's evaluation reward).
    :param vlines: label -> x of a dotted vertical line (e.g. where learning starts).
    :param colours: label -> matplotlib colour (default: :data:`COLOURS` in order).
    :param xlabel: x-axis label.
    :param ylabel: y-axis label.
    :param title: figure title.
    :return: the written path.
    """
    plt = _pyplot()
    fig, axis = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for (label, curve), default in zip(curves.items(), COLOURS):
        colour = (colours or {}).get(label, default)
        x, mean = (np.asarray(curve[key], dtype=float) for key in ("x", "mean"))
        low, high = _band(curve, mean)
        axis.plot(x, mean, color=colour, lw=2, label=label)
        axis.fill_between(x, low, high, color=colour, alpha=0.2, lw=0)
    for (label, line), colour in zip((baselines or {}).items(), COLOURS[::-1]):
        axis.axhline(line["mean"], color=colour, ls="--", label=label)
        low, high = _band(line, np.asarray(line["mean"], dtype=float))
        axis.axhspan(float(low), float(high), color=colour, alpha=0.1, lw=0)
    for label, x_line in (vlines or {}).items():
        axis.axvline(x_line, color="black", ls=":", lw=1, label=label)
    axis.xaxis.get_major_locator().set_params(integer=True)  # episodes
    axis.set_xlabel(xlabel)
    axis.set_ylabel(ylabel)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8, loc="best")
    axis.set_title(title)
    return _save(plt, fig, path)


def plot_sweep(
    x: Sequence[float],
    series: Mapping[str, Mapping[str, Mapping[str, Sequence[float]]]],
    path: str | Path,
    panels: Sequence[tuple[str, str]],
    xlabel: str,
    title: str,
    colours: Mapping[str, str] | None = None,
    ticks: Sequence[str] | None = None,
) -> Path:
    """Grouped bars of evaluation metrics against a swept scenario value, with error bars.

    :param x: the swept values (one group of bars each).
    :param series: label -> metric -> ``{"mean": [...], "low": [...], "high": [...]}`` (CI error bars; NaN
        where a configuration has no data) or ``{"mean", "std"}`` (one entry per ``x``).
    :param path: PNG to write.
    :param panels: ``(metric, y label)`` per panel, side by side.
    :param xlabel: x-axis label.
    :param title: figure title.
    :param colours: label -> matplotlib colour (default: :data:`COLOURS` in order).
    :param ticks: group labels (default: the values of ``x``).
    :return: the written path.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 4.5), squeeze=False, constrained_layout=True)
    groups = np.arange(len(x))
    width = 0.8 / max(len(series), 1)
    for axis, (metric, ylabel) in zip(axes[0], panels):
        for index, ((label, metrics), default) in enumerate(zip(series.items(), COLOURS)):
            colour = (colours or {}).get(label, default)
            offsets = groups - 0.4 + width * (index + 0.5)
            mean = np.asarray(metrics[metric]["mean"], dtype=float)
            low, high = _band(metrics[metric], mean)
            axis.bar(
                offsets, mean, width, yerr=np.stack([mean - low, high - mean]), color=colour, capsize=2, label=label
            )
        axis.set_xticks(groups, list(ticks) if ticks is not None else [f"{value:g}" for value in x])
        axis.set_xlabel(xlabel)
        axis.set_ylabel(ylabel)
        axis.grid(alpha=0.3, axis="y")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    fig.suptitle(title)
    return _save(plt, fig, path)


def plot_profiles(
    profiles: Mapping[str, Any],
    path: str | Path,
    xlabel: str = "final evaluation episode reward tau",
    title: str = "Performance profiles",
    colours: Mapping[str, str] | None = None,
) -> Path:
    """rliable performance profiles: fraction of runs (seeds) with a score above tau, with CI bands.

    :param profiles: :func:`experiments.stats.performance_profiles`'s dict (``tau``, ``profiles``).
    :param path: PNG to write.
    :return: the written path.
    """
    plt = _pyplot()
    fig, axis = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    tau = np.asarray(profiles["tau"], dtype=float)
    for (label, curve), default in zip(profiles["profiles"].items(), COLOURS):
        colour = (colours or {}).get(label, default)
        axis.plot(tau, curve["profile"], color=colour, lw=2, label=label)
        axis.fill_between(tau, curve["low"], curve["high"], color=colour, alpha=0.2, lw=0)
    axis.set_xlabel(xlabel)
    axis.set_ylabel("fraction of seeds with mean score > tau")
    axis.set_ylim(-0.02, 1.02)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8, loc="best")
    axis.set_title(title)
    return _save(plt, fig, path)


def plot_trajectories_3d(
    positions: np.ndarray,
    path: str | Path,
    area_x: tuple[float, float],
    area_y: tuple[float, float],
    altitude: tuple[float, float],
    ris_center: tuple[float, float, float],
    users: np.ndarray | None = None,
    title: str = "UAV trajectories",
) -> Path:
    """A 3D view and a top view of one episode's swarm flight (the paper's Fig. 6).

    :param positions: UAV positions ``(T + 1, N, 3)`` in m (start included).
    :param path: PNG to write.
    :param area_x: flight box x range (m).
    :param area_y: flight box y range (m).
    :param altitude: flight box z range (m).
    :param ris_center: STAR-RIS centre (m).
    :param users: user positions ``(T + 1, 2, 2)`` (user K then J, x-y in m; drawn on the ground).
    :param title: figure title.
    :return: the written path.
    """
    plt = _pyplot()
    positions = np.asarray(positions, dtype=float)
    fig = plt.figure(figsize=(13, 6), constrained_layout=True)
    axis = fig.add_subplot(1, 2, 1, projection="3d")
    colours = plt.cm.viridis(np.linspace(0, 1, positions.shape[1]))
    for m in range(positions.shape[1]):
        axis.plot(positions[:, m, 0], positions[:, m, 1], positions[:, m, 2], color=colours[m], lw=1.2)
        axis.scatter(*positions[0, m], color=colours[m], marker="o", s=12)
        axis.scatter(*positions[-1, m], color=colours[m], marker="s", s=16)
    # Flight box: its 12 edges from the 8 corners (corner pairs that differ in one coordinate).
    corners = np.array(np.meshgrid(area_x, area_y, altitude, indexing="ij")).reshape(3, -1).T
    pairs = np.argwhere(np.triu(np.sum(corners[:, None, :] != corners[None, :, :], axis=-1) == 1))
    for k, (i, j) in enumerate(pairs):
        axis.plot(*corners[[i, j]].T, color="gray", ls="--", lw=0.8, label=None if k else "flight box")
    if users is not None:
        track = np.asarray(users, dtype=float)
        for u, (name, colour) in enumerate(USER_STYLES):
            axis.plot(track[:, u, 0], track[:, u, 1], np.zeros(len(track)), ":", color=colour, lw=1.2, label=name)
    axis.scatter(*ris_center, marker="*", color="black", s=150, label="STAR-RIS")
    axis.plot([ris_center[0]] * 2, [ris_center[1]] * 2, [0.0, ris_center[2]], color="black", lw=2)
    axis.set_xlabel("x (m)")
    axis.set_ylabel("y (m)")
    axis.set_zlabel("z (m)")
    axis.set_title("3D view: circles start, squares end")
    axis.legend(fontsize=8, loc="upper left")
    top = fig.add_subplot(1, 2, 2)
    _draw_top_view(plt, top, positions, area_x, area_y, (ris_center[0], ris_center[1]), users)
    top.set_title("top view")
    fig.suptitle(title)
    return _save(plt, fig, path)


def plot_landscape(
    ys: Sequence[float],
    zs: Sequence[float],
    values: np.ndarray,
    path: str | Path,
    points: Mapping[str, tuple[float, float]] | None = None,
    label: str = "episode reward of the held formation",
) -> Path:
    """Heat map of ``values`` (shape ``(len(ys), len(zs))``) over the anchors ``(y, z)`` (m), each cell
    annotated, with optional ``points`` (label -> ``(y, z)``, e.g. where trained swarms ended) on top."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    grid = np.asarray(values, dtype=float)
    mesh = ax.pcolormesh(zs, ys, grid, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=label)
    for i, y in enumerate(ys):
        for j, z in enumerate(zs):
            ax.text(z, y, f"{grid[i, j]:.0f}", ha="center", va="center", color="white", fontsize=8)
    for name, (y, z) in (points or {}).items():
        ax.plot(z, y, marker="o", color="tab:red", markeredgecolor="white")
        ax.annotate(name, (z, y), textcoords="offset points", xytext=(6, 4), color="tab:red", fontsize=8)
    ax.set_xlabel("formation altitude z (m)")
    ax.set_ylabel("formation y (m); the STAR-RIS side is up")
    ax.set_title("Where holding a formation pays (x = box centre)")
    return _save(plt, fig, path)
