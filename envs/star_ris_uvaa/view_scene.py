"""The 3D scene of the episode viewer (:mod:`star_ris_uvaa.view`): one scene per episode.

Static traces (flight box, user regions, every UAV's and user's track) are drawn once; the dynamic ones
(the UAVs, the users, the beam, the STAR-RIS) have a fixed style and a per-slot state, so that a frame of
the slider carries only what changes. plotly is imported by the functions that draw.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .episode import Episode, SceneGeometry
from .extras import require

__all__ = ["SPLIT_COLOURSCALE", "EpisodeScene", "scene_ranges", "split_colour", "uav_colours"]

BLUE, ORANGE, GOLD, GREY = "#1f77b4", "#ff7f0e", "#d6a200", "#969696"
#: The STAR-RIS split ``a^R`` as a colour: 0 (all transmitted, toward J) orange, 1 (all reflected, toward K) blue.
SPLIT_COLOURSCALE = [[0.0, ORANGE], [1.0, BLUE]]
#: Smallest drawn width / height of the STAR-RIS (m): its real size (under 1 m) would be invisible.
RIS_DRAWN_SIZE = (12.0, 8.0)


def plotly_objects() -> Any:
    """``plotly.graph_objects``, or an error naming the ``view`` extra."""
    return require("plotly.graph_objects", "view")


def uav_colours(n: int) -> list[str]:
    """One colour per UAV (plotly's qualitative ``Dark24``, repeated past 24 UAVs)."""
    palette = require("plotly.colors", "view").qualitative.Dark24
    return [palette[m % len(palette)] for m in range(n)]


def split_colour(split: float) -> str:
    """The colour of :data:`SPLIT_COLOURSCALE` at ``split`` (0.5 when not chosen yet)."""
    share = 0.5 if not np.isfinite(split) else float(np.clip(split, 0.0, 1.0))
    return str(require("plotly.colors", "view").sample_colorscale(SPLIT_COLOURSCALE, [share])[0])


def _box_edges(low: Sequence[float], high: Sequence[float]) -> tuple[list[float | None], ...]:
    """x, y, z of the 12 edges of an axis-aligned box, as one line trace (None breaks the line)."""
    (x0, y0, z0), (x1, y1, z1) = low, high
    ring_x, ring_y = [x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0]
    xs: list[float | None] = [*ring_x, None, *ring_x, None]
    ys: list[float | None] = [*ring_y, None, *ring_y, None]
    zs: list[float | None] = [*[z0] * 5, None, *[z1] * 5, None]
    for x, y in zip(ring_x[:4], ring_y[:4]):
        xs += [x, x, None]
        ys += [y, y, None]
        zs += [z0, z1, None]
    return xs, ys, zs


def _rectangle(low: Sequence[float], high: Sequence[float], z: float) -> tuple[list[float], ...]:
    (x0, y0), (x1, y1) = low, high
    return [x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], [z] * 5


def _ris_outline(geometry: SceneGeometry) -> tuple[list[float], ...]:
    """The STAR-RIS rectangle in its plane ``y = y_ris`` (at least :data:`RIS_DRAWN_SIZE`)."""
    x, y, z = geometry.ris_center
    half_w = max(geometry.ris_size[0], RIS_DRAWN_SIZE[0]) / 2
    half_h = max(geometry.ris_size[1], RIS_DRAWN_SIZE[1]) / 2
    return (
        [x - half_w, x + half_w, x + half_w, x - half_w, x - half_w],
        [y] * 5,
        [z - half_h, z - half_h, z + half_h, z + half_h, z - half_h],
    )


def scene_ranges(episodes: Sequence[Episode]) -> tuple[tuple[float, float], ...]:
    """Axis ranges (m) shared by the scenes: every box, region, STAR-RIS and position, plus a margin."""
    points: list[np.ndarray] = []
    for episode in episodes:
        g = episode.geometry
        regions = np.asarray(g.user_regions, dtype=float).reshape(-1, 2)
        users = episode.user_positions.reshape(-1, 2)
        points += [episode.uav_positions.reshape(-1, 3), np.column_stack([users, np.zeros(len(users))])]
        corners = np.array([g.area_low, g.area_high, g.ris_center], dtype=float)
        points += [np.column_stack([regions, np.zeros(len(regions))]), corners]
    stacked = np.concatenate(points)
    low, high = stacked.min(axis=0), stacked.max(axis=0)
    low[2] = 0.0
    margin = 0.05 * (high - low).max()
    return tuple((float(lo - margin), float(hi + margin)) for lo, hi in zip(low, high))


def _track_data(episode: Episode) -> tuple[np.ndarray, str]:
    """Hover data of the tracks, shape ``(T + 1, N, 6)``: slot, ``I_m``, the slot energy and eq. 15's terms
    (J; None where unknown, e.g. at slot 0), and the hover template that reads it."""
    n_rows, n = episode.n_slots + 1, episode.n_uavs
    data = np.full((n_rows, n, 6), np.nan)
    data[:, :, 0] = np.arange(n_rows)[:, None]
    data[1:, :, 1], data[1:, :, 2] = episode.excitation, episode.energy_j
    terms = episode.energy_terms()
    template = "slot %{customdata[0]}<br>I_m %{customdata[1]:.2f}<br>E %{customdata[2]:.0f} J"
    if terms is not None:
        data[1:, :, 3], data[1:, :, 4], data[1:, :, 5] = terms["propulsion"], terms["kinetic"], terms["potential"]
        template += " = P(v)dl %{customdata[3]:.0f} + kinetic %{customdata[4]:+.0f} + potential %{customdata[5]:+.0f} J"
    hover = data.astype(object)
    hover[~np.isfinite(data)] = None
    return hover, template


class EpisodeScene:
    """The 3D traces of one episode, with one colour per UAV.

    :param episode: the episode.
    :param label: its name in the legend's hover texts.
    :param first: whether this is the first scene (its traces carry the legend entries).
    """

    def __init__(self, episode: Episode, label: str, first: bool = True) -> None:
        self.episode, self.label, self.first = episode, label, first
        self.ris = np.asarray(episode.geometry.ris_center, dtype=float)
        self.colours = uav_colours(episode.n_uavs)

    def slot(self, t: int) -> int:
        """``t`` clamped to this episode's slots (a shorter episode stays at its last slot)."""
        return int(min(max(t, 0), self.episode.n_slots))

    def split(self, t: int) -> float:
        t = self.slot(t)
        return float(self.episode.reflection_split[t - 1]) if t > 0 else 0.5

    def weights(self, t: int) -> np.ndarray:
        """``I_m`` of the slot that led to state ``t``, shape ``(N,)`` (NaN at ``t = 0`` or where unrecorded)."""
        t = self.slot(t)
        return self.episode.excitation[t - 1] if t > 0 else np.full(self.episode.n_uavs, np.nan)

    def static_traces(self) -> list[Any]:
        """Flight box, user regions, the UAVs' tracks (marker size = ``I_m``; hover: ``I_m`` and eq. 15's terms),
        the users' tracks."""
        go, ep = plotly_objects(), self.episode
        xs, ys, zs = _box_edges(ep.geometry.area_low, ep.geometry.area_high)
        line = {"color": GREY, "width": 2}
        traces = [go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", name="flight box", line=line, showlegend=self.first)]
        for (low, high), colour, name in zip(ep.geometry.user_regions, (BLUE, ORANGE), "KJ"):
            rx, ry, rz = _rectangle(low, high, 0.0)
            dashed = {"color": colour, "width": 2, "dash": "dash"}
            traces.append(
                go.Scatter3d(
                    x=rx, y=ry, z=rz, mode="lines", name=f"user {name} region", line=dashed, showlegend=self.first
                )
            )
        weights = np.vstack([np.full((1, ep.n_uavs), np.nan), ep.excitation])
        sizes = np.where(np.isfinite(weights), 2.0 + 5.0 * np.nan_to_num(weights), 2.0)
        data, template = _track_data(ep)
        for m in range(ep.n_uavs):
            track = ep.uav_positions[:, m]
            traces.append(
                go.Scatter3d(
                    x=track[:, 0],
                    y=track[:, 1],
                    z=track[:, 2],
                    mode="lines+markers",
                    name=f"UAV {m}",
                    line={"color": self.colours[m], "width": 3},
                    marker={"color": self.colours[m], "size": sizes[:, m], "line": {"width": 0}},
                    customdata=data[:, m],
                    hovertemplate=f"{self.label}<br>UAV {m}, {template}<extra></extra>",
                    legendgroup=f"uav {m}",
                    showlegend=self.first,
                )
            )
        for u, (colour, name) in enumerate(zip((BLUE, ORANGE), "KJ")):
            track = ep.user_positions[:, u]
            traces.append(
                go.Scatter3d(
                    x=track[:, 0],
                    y=track[:, 1],
                    z=np.zeros(len(track)),
                    mode="lines",
                    name=f"user {name} track",
                    line={"color": colour, "width": 3},
                    showlegend=self.first,
                )
            )
        return traces

    def dynamic_style(self) -> list[dict[str, Any]]:
        """What does not change between slots, one dict per dynamic trace (all ``scatter3d``)."""
        ris_x, ris_y, ris_z = _ris_outline(self.episode.geometry)
        legend = {"showlegend": self.first}

        def segment(name: str, colour: str) -> dict[str, Any]:
            return {"mode": "lines", "name": name, "line": {"color": colour}, "hoverinfo": "name", **legend}

        return [
            {
                "mode": "markers",
                "name": "UAVs now (size = I_m)",
                "marker": {"color": self.colours, "line": {"width": 1, "color": "#222"}},
                "hoverinfo": "text",
                **legend,
            },
            {
                "mode": "markers+text",
                "name": "users now",
                "text": ["K", "J"],
                "z": [0.0, 0.0],
                "marker": {"size": 6, "color": [BLUE, ORANGE], "symbol": "square"},
                **legend,
            },
            {**segment("beam to the STAR-RIS", GOLD), "line": {"color": GOLD, "width": 6}},
            segment("reflected (to K)", BLUE),
            segment("transmitted (to J)", ORANGE),
            {
                "x": ris_x,
                "y": ris_y,
                "z": ris_z,
                "mode": "lines",
                "name": "STAR-RIS (enlarged, colour = a^R)",
                "surfaceaxis": 1,
                "line": {"color": "#222", "width": 3},
                "hoverinfo": "text",
                **legend,
            },
        ]

    def dynamic_state(self, t: int) -> list[dict[str, Any]]:
        """What slot ``t`` shows, in the order of :meth:`dynamic_style`."""
        t = self.slot(t)
        ep, ris = self.episode, self.ris
        uavs, users = ep.uav_positions[t], ep.user_positions[t]
        weights, split = self.weights(t), self.split(t)
        sizes = np.where(np.isfinite(weights), 4.0 + 8.0 * np.nan_to_num(weights), 7.0)
        hover = [
            f"UAV {m}<br>({x:.1f}, {y:.1f}, {z:.1f}) m<br>I_m = {w:.2f}" if np.isfinite(w) else f"UAV {m}"
            for m, ((x, y, z), w) in enumerate(zip(uavs, weights))
        ]
        centre = uavs.mean(axis=0)
        user_k, user_j = np.append(users[0], 0.0), np.append(users[1], 0.0)

        def segment(a: np.ndarray, b: np.ndarray) -> dict[str, Any]:
            return {"x": [a[0], b[0]], "y": [a[1], b[1]], "z": [a[2], b[2]]}

        return [
            {"x": uavs[:, 0], "y": uavs[:, 1], "z": uavs[:, 2], "marker": {"size": sizes}, "hovertext": hover},
            {"x": users[:, 0], "y": users[:, 1]},
            segment(centre, ris),
            {**segment(ris, user_k), "line": {"width": 1 + 9 * split}},
            {**segment(ris, user_j), "line": {"width": 1 + 9 * (1 - split)}},
            {"surfacecolor": split_colour(split), "hovertext": f"STAR-RIS a^R = {split:.2f}"},
        ]
