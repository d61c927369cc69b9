"""An interactive 3D viewer of one saved episode: a self-contained HTML page written by plotly.

``python -m star_ris_uvaa.view EPISODE.npz [-o EPISODE.html] [--title TEXT]`` reads a file of
:mod:`star_ris_uvaa.episode` and writes one HTML file (plotly.js embedded: it opens offline, in any
browser). The page has

- a 3D scene: the flight box, the users' regions, the STAR-RIS (drawn enlarged; its colour is the energy
  split ``a^R``, blue = all reflected toward K, orange = all transmitted toward J), the UAVs' and users'
  whole tracks, and for the shown slot the UAVs (size = excitation weight ``I_m``), the users, and the
  beam from the swarm's centre to the STAR-RIS and on to K and J (widths = the split);
- linked plots over the episode: sum rate, per-user rates, the swarm's propulsion energy, the split,
  each with a marker at the shown slot;
- a time slider (and play / pause buttons) that replays the slots.

Everything is plotly's own figure JSON and ``plotly.js``; no JavaScript is written here. plotly is
imported by the functions that draw (``pip install star-ris-uvaa[view]``); the simulator does not need it.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .episode import Episode, SceneGeometry

__all__ = ["episode_figure", "main", "write_episode_html"]

BLUE, ORANGE, GOLD, GREY = "#1f77b4", "#ff7f0e", "#d6a200", "#969696"
#: Smallest drawn width / height of the STAR-RIS (m): its real size (under 1 m) would be invisible.
RIS_DRAWN_SIZE = (12.0, 8.0)
#: The ``div`` id of the figure in the page.
DIV_ID = "episode"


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


def _split_colour(split: float) -> str:
    """Blue (all reflected) to orange (all transmitted)."""
    share = 0.5 if not np.isfinite(split) else float(np.clip(split, 0.0, 1.0))
    blue, orange = np.array([31, 119, 180]), np.array([255, 127, 14])
    red, green, bl = (share * blue + (1.0 - share) * orange).round().astype(int)
    return f"rgb({red},{green},{bl})"


class _Dynamic:
    """The traces that change with the slot, built for any slot ``t`` in ``0 .. T``."""

    def __init__(self, episode: Episode) -> None:
        self.episode = episode
        self.ris = np.asarray(episode.geometry.ris_center, dtype=float)

    def split(self, t: int) -> float:
        return float(self.episode.reflection_split[t - 1]) if t > 0 else 0.5

    def traces(self, t: int) -> list[Any]:
        import plotly.graph_objects as go

        ep, ris = self.episode, self.ris
        uavs, users = ep.uav_positions[t], ep.user_positions[t]
        weights = ep.excitation[t - 1] if t > 0 else np.full(ep.n_uavs, np.nan)
        sizes = np.where(np.isfinite(weights), 4.0 + 8.0 * np.nan_to_num(weights), 7.0)
        split = self.split(t)
        centre = uavs.mean(axis=0)
        user_k, user_j = np.append(users[0], 0.0), np.append(users[1], 0.0)
        hover = [
            f"UAV {m}<br>({x:.1f}, {y:.1f}, {z:.1f}) m<br>I = {w:.2f}" if np.isfinite(w) else f"UAV {m}"
            for m, ((x, y, z), w) in enumerate(zip(uavs, weights))
        ]
        ris_x, ris_y, ris_z = _ris_outline(ep.geometry)

        def segment(a: Any, b: Any, name: str, colour: str, width: float) -> Any:
            return go.Scatter3d(
                x=[a[0], b[0]],
                y=[a[1], b[1]],
                z=[a[2], b[2]],
                mode="lines",
                name=name,
                line={"color": colour, "width": width},
            )

        uav_marker = {"size": sizes, "color": list(range(ep.n_uavs)), "colorscale": "Viridis", "line": {"width": 1}}
        user_marker = {"size": 6, "color": [BLUE, ORANGE], "symbol": "square"}
        traces = [
            go.Scatter3d(
                x=uavs[:, 0],
                y=uavs[:, 1],
                z=uavs[:, 2],
                mode="markers",
                name="UAVs (size = I_m)",
                marker=uav_marker,
                hovertext=hover,
                hoverinfo="text",
            ),
            go.Scatter3d(
                x=[user_k[0], user_j[0]],
                y=[user_k[1], user_j[1]],
                z=[0.0, 0.0],
                mode="markers+text",
                name="users",
                text=["K", "J"],
                marker=user_marker,
            ),
            segment(centre, ris, "beam to the STAR-RIS", GOLD, 6),
            segment(ris, user_k, "reflected (to K)", BLUE, 1 + 9 * split),
            segment(ris, user_j, "transmitted (to J)", ORANGE, 1 + 9 * (1 - split)),
            go.Scatter3d(
                x=ris_x,
                y=ris_y,
                z=ris_z,
                mode="lines",
                name="STAR-RIS (enlarged, colour = a^R)",
                surfaceaxis=1,
                surfacecolor=_split_colour(split),
                line={"color": "#222", "width": 3},
                hovertext=f"STAR-RIS a^R = {split:.2f}",
                hoverinfo="text",
            ),
        ]
        now = {"size": 10, "color": "#d62728", "symbol": "diamond"}
        for name, values in self.series().items():
            y = [float(values[t - 1])] if t > 0 else []
            x = [t] if t > 0 else []
            traces.append(go.Scatter(x=x, y=y, mode="markers", name=f"{name} now", showlegend=False, marker=now))
        return traces

    def series(self) -> dict[str, np.ndarray]:
        """The plotted series (one value per slot ``1 .. T``) in plot order."""
        ep = self.episode
        return {
            "sum rate": ep.rate_bps / 1e6,
            "K": ep.rate_k_bps / 1e6,
            "J": ep.rate_j_bps / 1e6,
            "energy": ep.energy_j.sum(axis=1) / 1e3,
            "split": ep.reflection_split,
        }

    def title(self, t: int) -> str:
        ep = self.episode
        if t == 0:
            return f"slot 0 / {ep.n_slots} (after reset)"
        i = t - 1
        return (
            f"slot {t} / {ep.n_slots}: sum rate {ep.rate_bps[i] / 1e6:.3f} Mbit/s (K {ep.rate_k_bps[i] / 1e6:.3f}, "
            f"J {ep.rate_j_bps[i] / 1e6:.3f}), energy {ep.energy_j[i].sum() / 1e3:.2f} kJ, "
            f"a^R = {ep.reflection_split[i]:.2f}"
        )


SERIES_ROWS = {"sum rate": 1, "K": 2, "J": 2, "energy": 3, "split": 4}
SERIES_STYLE = {"sum rate": "#2ca02c", "K": BLUE, "J": ORANGE, "energy": "#8c564b", "split": "#9467bd"}


def episode_figure(episode: Episode, title: str | None = None, slot: int = 0) -> Any:
    """The viewer's plotly ``Figure`` of ``episode``, showing ``slot`` first (0 = after reset).

    Trace order: the static 3D traces (box, regions, tracks), the dynamic 3D traces, the series, the
    series' current-slot markers; every frame (one per slot, named ``"0" .. "T"``) updates the dynamic ones.
    """
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    geometry, dynamic = episode.geometry, _Dynamic(episode)
    figure = make_subplots(
        rows=4,
        cols=2,
        column_widths=[0.58, 0.42],
        horizontal_spacing=0.06,
        vertical_spacing=0.05,
        shared_xaxes=True,
        specs=[
            [{"type": "scene", "rowspan": 4}, {"type": "xy"}],
            [None, {"type": "xy"}],
            [None, {"type": "xy"}],
            [None, {"type": "xy"}],
        ],
        subplot_titles=(
            "",
            "sum rate (Mbit/s)",
            "per-user rate (Mbit/s)",
            "UAV energy per slot (kJ, all UAVs)",
            "STAR-RIS split a^R (reflected share)",
        ),
    )
    xs, ys, zs = _box_edges(geometry.area_low, geometry.area_high)
    static = [go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", name="flight box", line={"color": GREY, "width": 2})]
    for (low, high), colour, name in zip(geometry.user_regions, (BLUE, ORANGE), ("K", "J")):
        rx, ry, rz = _rectangle(low, high, 0.0)
        static.append(
            go.Scatter3d(
                x=rx,
                y=ry,
                z=rz,
                mode="lines",
                name=f"user {name} region",
                line={"color": colour, "width": 2, "dash": "dash"},
            )
        )
    for m in range(episode.n_uavs):
        track = episode.uav_positions[:, m]
        static.append(
            go.Scatter3d(
                x=track[:, 0],
                y=track[:, 1],
                z=track[:, 2],
                mode="lines",
                name=f"UAV {m} track",
                line={"color": GREY, "width": 2},
                opacity=0.5,
                showlegend=m == 0,
                legendgroup="tracks",
            )
        )
    for u, (colour, name) in enumerate(zip((BLUE, ORANGE), "KJ")):
        track = episode.user_positions[:, u]
        static.append(
            go.Scatter3d(
                x=track[:, 0],
                y=track[:, 1],
                z=np.zeros(len(track)),
                mode="lines",
                name=f"user {name} track",
                line={"color": colour, "width": 3},
            )
        )
    for trace in static:
        figure.add_trace(trace, row=1, col=1)
    first_dynamic = len(figure.data)
    initial = dynamic.traces(slot)
    n_scene = 6
    for trace in initial[:n_scene]:
        figure.add_trace(trace, row=1, col=1)
    slots = np.arange(1, episode.n_slots + 1)
    for name, values in dynamic.series().items():
        figure.add_trace(
            go.Scatter(
                x=slots,
                y=values,
                mode="lines",
                name=name,
                line={"color": SERIES_STYLE[name]},
                showlegend=name in ("K", "J"),
            ),
            row=SERIES_ROWS[name],
            col=2,
        )
    for name, trace in zip(dynamic.series(), initial[n_scene:]):
        figure.add_trace(trace, row=SERIES_ROWS[name], col=2)
    dynamic_indices = list(range(first_dynamic, first_dynamic + n_scene)) + list(
        range(len(figure.data) - len(initial) + n_scene, len(figure.data))
    )
    figure.frames = [
        go.Frame(
            name=str(t), data=dynamic.traces(t), traces=dynamic_indices, layout={"title": {"text": dynamic.title(t)}}
        )
        for t in range(episode.n_slots + 1)
    ]
    step_args = {"mode": "immediate", "frame": {"duration": 0, "redraw": True}, "transition": {"duration": 0}}
    every = max(1, round(episode.n_slots / 20))  # at most about 20 tick labels; the title names the slot
    steps = [
        {"method": "animate", "label": str(t) if t % every == 0 else "", "value": str(t), "args": [[str(t)], step_args]}
        for t in range(episode.n_slots + 1)
    ]
    play = {"frame": {"duration": 200, "redraw": True}, "transition": {"duration": 0}, "fromcurrent": True}
    pause = {"mode": "immediate", "frame": {"duration": 0, "redraw": False}}
    spans = np.array([*_scene_ranges(episode)], dtype=float)
    aspect = (spans[:, 1] - spans[:, 0]) / (spans[:, 1] - spans[:, 0]).max()
    figure.update_layout(
        title={"text": dynamic.title(slot), "x": 0.01},
        height=780,
        margin={"l": 10, "r": 10, "t": 90, "b": 60},
        legend={"x": 0.0, "y": 1.0, "font": {"size": 10}, "bgcolor": "rgba(255,255,255,0.6)"},
        hovermode="closest",
        scene={
            "xaxis": {"title": "x (m)", "range": list(spans[0])},
            "yaxis": {"title": "y (m)", "range": list(spans[1])},
            "zaxis": {"title": "z (m)", "range": list(spans[2])},
            "aspectmode": "manual",
            "aspectratio": dict(zip("xyz", aspect.tolist())),
            "camera": {"eye": {"x": 1.0, "y": -1.25, "z": 0.7}},
            "domain": {"x": [0.15, 0.56], "y": [0.0, 1.0]},
        },
        sliders=[
            {
                "active": slot,
                "steps": steps,
                "currentvalue": {"visible": False},
                "pad": {"t": 45},
                "x": 0.06,
                "len": 0.94,
            }
        ],
        updatemenus=[
            {
                "type": "buttons",
                "showactive": False,
                "x": 0.0,
                "y": 0.0,
                "xanchor": "left",
                "yanchor": "top",
                "pad": {"t": 30},
                "direction": "left",
                "buttons": [
                    {"label": "play", "method": "animate", "args": [None, play]},
                    {"label": "pause", "method": "animate", "args": [[None], pause]},
                ],
            }
        ],
        meta={"n_slots": episode.n_slots, "n_uavs": episode.n_uavs, "dynamic_traces": dynamic_indices},
    )
    if title:
        figure.update_layout(
            annotations=[
                *figure.layout.annotations,
                {
                    "text": title,
                    "xref": "paper",
                    "yref": "paper",
                    "x": 0.0,
                    "y": 1.07,
                    "showarrow": False,
                    "xanchor": "left",
                    "font": {"color": "#555"},
                },
            ]
        )
    figure.update_xaxes(title_text="slot", row=4, col=2)
    figure.update_yaxes(range=[-0.05, 1.05], row=4, col=2)
    return figure


def _scene_ranges(episode: Episode) -> tuple[tuple[float, float], ...]:
    """Axis ranges of the 3D scene: the box, the regions, the STAR-RIS, every position, a margin."""
    g = episode.geometry
    regions = np.asarray(g.user_regions, dtype=float)
    points = np.concatenate(
        [
            episode.uav_positions.reshape(-1, 3),
            np.column_stack([episode.user_positions.reshape(-1, 2), np.zeros(episode.user_positions.size // 2)]),
            np.column_stack([regions.reshape(-1, 2), np.zeros(4)]),
            [g.area_low, g.area_high, g.ris_center],
        ]
    )
    low, high = points.min(axis=0), points.max(axis=0)
    low[2] = 0.0
    margin = 0.05 * (high - low).max()
    return tuple((float(lo - margin), float(hi + margin)) for lo, hi in zip(low, high))


def write_episode_html(episode: Episode | str | Path, path: str | Path, title: str | None = None) -> Path:
    """Write the viewer page of ``episode`` (an :class:`Episode` or a saved file) to ``path``; returns it."""
    if not isinstance(episode, Episode):
        episode = Episode.load(episode)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure = episode_figure(episode, title=title)
    figure.write_html(
        str(path),
        include_plotlyjs=True,
        full_html=True,
        auto_play=False,
        div_id=DIV_ID,
        config={"displaylogo": False, "responsive": True},
    )
    return path


def main(argv: Sequence[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(
        prog="python -m star_ris_uvaa.view", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("episode", type=Path, help="a saved episode (.npz, star_ris_uvaa.episode)")
    parser.add_argument("-o", "--out", type=Path, help="the HTML file (default: the episode's name with .html)")
    parser.add_argument("--title", help="a line above the figure (default: the file's label and seed)")
    args = parser.parse_args(argv)
    episode = Episode.load(args.episode)
    title = args.title
    if title is None:
        meta = episode.metadata
        parts = [str(meta[key]) for key in ("label", "policy") if meta.get(key)]
        if meta.get("seed") is not None:
            parts.append(f"env seed {meta['seed']}")
        title = ", ".join([args.episode.name, *parts])
    out = write_episode_html(episode, args.out or args.episode.with_suffix(".html"), title=title)
    print(f"wrote {out} ({episode.n_slots} slots, {episode.n_uavs} UAVs)")
    return out


if __name__ == "__main__":
    main()
