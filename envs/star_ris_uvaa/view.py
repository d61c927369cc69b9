"""An interactive 3D viewer of saved episodes: one HTML page written by plotly, one or several episodes.

python -m star_ris_uvaa.view EPISODE.npz [MORE.npz ...] [-o PAGE.html] [--names A B] [--plotlyjs inline]

reads files of star_ris_uvaa.episode and writes one HTML page. Several files are shown side by side
(two policies on the same seed, say): a 3D scene per episode and their series overlaid. The page has

- per episode, a 3D scene: the flight box, the users' regions, the STAR-RIS (drawn enlarged; its colour
  is the energy split a^R on the colour scale of the split plot: blue = all reflected toward K, orange =
  all transmitted toward J), each UAV's track in its own colour (marker size = its excitation weight
  I_m; hover: I_m and the slot energy's terms), the users' tracks, and for the shown slot the UAVs, the
  users and the beam from the swarm's centre to the STAR-RIS and on to K and J (widths = the split);
- linked plots over the episode: sum rate, per-user rates, the swarm's propulsion energy (eq. 15; it can
  be negative, the plot says why), the split a^R with its colour scale, and per episode a UAV x slot
  map of the excitation weights I_m; each with a marker at the shown slot;
- play / pause buttons and a time slider that replays the slots.

--plotlyjs: "inline" (default) embeds plotly.js (about 5 MB per page, opens offline); "directory" writes
plotly.min.js once beside the page (each page is then small; the folder opens offline); "cdn" loads it
from the plotly CDN (small page, needs the internet). Everything is plotly's figure JSON and plotly.js;
no JavaScript is written here. plotly is the "view" extra: pip install "./envs[view]" from a clone.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .episode import Episode
from .extras import require
from .view_scene import BLUE, ORANGE, SPLIT_COLOURSCALE, EpisodeScene, plotly_objects, scene_ranges

__all__ = ["PLOTLYJS", "episode_figure", "episodes_figure", "main", "write_episode_html", "write_episodes_html"]

#: The ``div`` id of the figure in the page.
DIV_ID = "episode"
#: ``--plotlyjs`` choices -> plotly's ``include_plotlyjs``.
PLOTLYJS = {"inline": True, "directory": "directory", "cdn": "cdn"}
#: Line colours and dashes of the episodes in the shared plots.
EPISODE_COLOURS = ("#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf")
DASHES = ("solid", "dash", "dot", "dashdot")
SERIES_PANEL = {"sum rate": (2, "left"), "K": (2, "right"), "J": (2, "right"), "energy": (3, "left")}
SERIES_PANEL["split"] = (3, "right")
NEGATIVE_ENERGY = (
    "Eq. 15 (physics/energy.py): E = P(v) dl + m (vbar^2 - vbar_prev^2) / 2 + m g (z - z_prev).<br>"
    "A descent (z < z_prev) and a slow-down (vbar < vbar_prev) enter with a minus sign, as energy the UAV<br>"
    "gets back, so a slot in which they outweigh the propulsion P(v) dl has a negative energy."
)


def _series(episode: Episode) -> dict[str, np.ndarray]:
    """The plotted series (one value per slot ``1 .. T``) in plot order."""
    return {
        "sum rate": episode.rate_bps / 1e6,
        "K": episode.rate_k_bps / 1e6,
        "J": episode.rate_j_bps / 1e6,
        "energy": episode.energy_j.sum(axis=1) / 1e3,
        "split": episode.reflection_split,
    }


def _energy_hover(episode: Episode) -> tuple[np.ndarray, str]:
    """customdata ``(T, 4)`` and hover template of the swarm's energy: eq. 15's terms summed over the UAVs
    (kJ) and how many UAVs spent a negative energy."""
    negative = (episode.energy_j < 0).sum(axis=1)
    terms = episode.energy_terms()
    template = "slot %{x}: E %{y:.2f} kJ"
    if terms is None:
        data = np.column_stack([np.zeros((episode.n_slots, 3)), negative])
    else:
        sums = [terms[k].sum(axis=1) / 1e3 for k in ("propulsion", "kinetic", "potential")]
        data = np.column_stack([*sums, negative])
        template += " = P(v)dl %{customdata[0]:.2f} + kinetic %{customdata[1]:+.2f} + potential %{customdata[2]:+.2f}"
    template += f"<br>%{{customdata[3]}} of {episode.n_uavs} UAVs below 0 (a descent or a slow-down, eq. 15)"
    return data, template


class _Layout:
    """Where things go in the grid: a row of scenes, two rows of shared plots, a row of excitation maps.

    Columns: ``2 n`` for ``n`` episodes; each scene and excitation map spans 2, each shared plot ``n``.
    """

    def __init__(self, names: Sequence[str]) -> None:
        self.n = n = len(names)
        scene_row = [cell for _ in range(n) for cell in ({"type": "scene", "colspan": 2}, None)]
        half = [{"type": "xy", "colspan": n}, *[None] * (n - 1)]
        map_row = [cell for _ in range(n) for cell in ({"type": "xy", "colspan": 2}, None)]
        self.specs = [scene_row, half + half, half + half, map_row]
        self.titles = [
            *names,
            "sum rate (Mbit/s)",
            "per-user rate (Mbit/s): K reflected, J transmitted",
            "UAV energy per slot (kJ, all UAVs; eq. 15, can be < 0)",
            "STAR-RIS split a^R (reflected share)",
            *(f"excitation weight I_m per UAV: {name}" if n > 1 else "excitation weight I_m per UAV" for name in names),
        ]

    def cell(self, row: int, side: str) -> dict[str, int]:
        return {"row": row, "col": 1 if side == "left" else self.n + 1}

    def own(self, row: int, index: int) -> dict[str, int]:
        """The cell of episode ``index`` in the scene row (1) or the excitation row (4)."""
        return {"row": row, "col": 2 * index + 1}


def _names(episodes: Sequence[Episode], names: Sequence[str] | None) -> list[str]:
    if names is None:
        meta = [e.metadata for e in episodes]
        names = [str(m.get("label") or m.get("policy") or f"episode {i}") for i, m in enumerate(meta)]
    if len(names) != len(episodes):
        raise ValueError(f"names: {len(names)} names for {len(episodes)} episodes")
    return list(names)


def _title(scenes: Sequence[EpisodeScene], t: int, n_slots: int) -> str:
    """The figure title at slot ``t``: the slot and each episode's rates, energy and split."""
    if t == 0:
        return f"slot 0 / {n_slots} (after reset)"
    parts = []
    for scene in scenes:
        ep, i = scene.episode, scene.slot(t) - 1
        rates = f"sum rate {ep.rate_bps[i] / 1e6:.3f} Mbit/s (K {ep.rate_k_bps[i] / 1e6:.3f}, "
        rates += f"J {ep.rate_j_bps[i] / 1e6:.3f})"
        text = f"{rates}, energy {ep.energy_j[i].sum() / 1e3:.2f} kJ, a^R = {ep.reflection_split[i]:.2f}"
        parts.append(text if len(scenes) == 1 else f"{scene.label[:24]}: {text}")
    return f"slot {t} / {n_slots}: " + "<br>".join(parts)


def _colourbar_at(axis: Any) -> dict[str, Any]:
    """A colour bar right of the figure, as high as ``axis`` (a plotly y axis)."""
    low, high = axis.domain
    return {"thickness": 12, "x": 1.01, "len": high - low, "y": low, "yanchor": "bottom", "lenmode": "fraction"}


def _series_traces(figure: Any, layout: _Layout, scene: EpisodeScene, index: int, colourbar: dict[str, Any]) -> None:
    """The episode's lines in the shared plots and its excitation map."""
    go, ep, n = plotly_objects(), scene.episode, layout.n
    slots = np.arange(1, ep.n_slots + 1)
    colour, dash = EPISODE_COLOURS[index % len(EPISODE_COLOURS)], DASHES[index % len(DASHES)]
    suffix = f" ({scene.label})" if n > 1 else ""
    energy_data, energy_template = _energy_hover(ep)
    for name, values in _series(ep).items():
        line = {"color": {"K": BLUE, "J": ORANGE}.get(name, colour), "dash": dash}
        extra: dict[str, Any] = {}
        if name == "energy":
            extra = {"customdata": energy_data, "hovertemplate": energy_template + "<extra></extra>"}
        if name == "split":
            marker = {"color": values, "colorscale": SPLIT_COLOURSCALE, "cmin": 0.0, "cmax": 1.0, "size": 5}
            extra = {"mode": "lines+markers", "marker": {**marker, "showscale": index == 0, "colorbar": colourbar}}
        trace = go.Scatter(x=slots, y=values, mode="lines", name=name + suffix, line=line, legendgroup=f"ep {index}")
        shown = name in ("K", "J") if n == 1 else name == "sum rate"
        trace.update(showlegend=shown, **extra)
        if n > 1 and shown:
            trace.update(name=f"{scene.label} ({dash} lines)")
        figure.add_trace(trace, **layout.cell(*SERIES_PANEL[name]))
    weights = ep.excitation.T
    map_axis = figure.get_subplot(**layout.own(4, 0)).yaxis
    figure.add_trace(
        go.Heatmap(
            x=slots,
            y=np.arange(ep.n_uavs),
            z=weights,
            zmin=0.0,
            zmax=1.0,
            colorscale="Viridis",
            showscale=index == 0,
            colorbar={**_colourbar_at(map_axis), "title": {"text": "I_m"}},
            hovertemplate="UAV %{y}, slot %{x}: I_m %{z:.2f}<extra></extra>",
            name=f"I_m{suffix}",
        ),
        **layout.own(4, index),
    )


def _now_style(layout: _Layout, n_uavs: int) -> list[tuple[dict[str, int], dict[str, Any]]]:
    """Cell and style of an episode's current-slot markers: one per series, then the line on its I_m map."""
    now = {"mode": "markers", "showlegend": False, "hoverinfo": "skip"}
    marker = {"size": 10, "color": "#d62728", "symbol": "diamond"}
    styles = [(layout.cell(*SERIES_PANEL[s]), {**now, "name": f"{s} now", "marker": marker}) for s in SERIES_PANEL]
    line = {"mode": "lines", "showlegend": False, "hoverinfo": "skip", "line": {"color": "#d62728", "width": 2}}
    return [*styles, ({"row": 4}, {**line, "name": "I_m now", "y": [-0.5, n_uavs - 0.5]})]


def _now_state(scene: EpisodeScene, t: int) -> list[dict[str, Any]]:
    t = scene.slot(t)
    series = _series(scene.episode).values()
    states = [{"x": [t] if t > 0 else [], "y": [float(v[t - 1])] if t > 0 else []} for v in series]
    return [*states, {"x": [t, t]}]


def episodes_figure(
    episodes: Sequence[Episode], names: Sequence[str] | None = None, title: str | None = None, slot: int = 0
) -> Any:
    """The viewer's plotly ``Figure`` of one or several episodes side by side, showing ``slot`` first.

    :param episodes: the episodes (any lengths; a shorter one stays at its last slot).
    :param names: one name per episode (default: its ``label`` or ``policy``), above its scene and in the legend.
    :param title: a line above the figure.
    :param slot: the slot shown first (0 = after reset).

    ``layout.meta["episodes"]`` holds, per episode, its name and the indices of its dynamic traces
    (``"scene"``: UAVs, users, beam, reflected, transmitted, STAR-RIS; ``"now"``: the markers of sum rate,
    K, J, energy, split and the line on its I_m map); ``layout.meta["dynamic_traces"]`` all of them, in
    the order every frame (one per slot, named ``"0" .. "T"``) updates them.
    """
    if not episodes:
        raise ValueError("episodes: give at least one episode")
    go = plotly_objects()
    make_subplots = require("plotly.subplots", "view").make_subplots
    names = _names(episodes, names)
    layout = _Layout(names)
    scenes = [EpisodeScene(e, name, first=i == 0) for i, (e, name) in enumerate(zip(episodes, names))]
    n_slots = max(e.n_slots for e in episodes)
    figure = make_subplots(
        rows=4,
        cols=2 * layout.n,
        specs=layout.specs,
        subplot_titles=layout.titles,
        row_heights=[0.46, 0.18, 0.18, 0.18],
        vertical_spacing=0.06,
        horizontal_spacing=0.04,
    )
    colourbar = {
        **_colourbar_at(figure.get_subplot(**layout.cell(3, "right")).yaxis),
        "title": {"text": "a^R"},
        "tickvals": [0.0, 0.5, 1.0],
        "ticktext": ["0: all to J", "0.5", "1: all to K"],
    }
    meta: list[dict[str, Any]] = []
    for index, scene in enumerate(scenes):
        for trace in scene.static_traces():
            figure.add_trace(trace, **layout.own(1, index))
        _series_traces(figure, layout, scene, index, colourbar)
    for index, scene in enumerate(scenes):
        entry: dict[str, Any] = {"name": scene.label, "n_slots": scene.episode.n_slots, "scene": [], "now": []}
        for style, state in zip(scene.dynamic_style(), scene.dynamic_state(slot)):
            entry["scene"].append(len(figure.data))
            figure.add_trace(go.Scatter3d(**style).update(state), **layout.own(1, index))
        for (cell, style), state in zip(_now_style(layout, scene.episode.n_uavs), _now_state(scene, slot)):
            entry["now"].append(len(figure.data))
            figure.add_trace(go.Scatter(**style).update(state), **{"col": 2 * index + 1, **cell})
        meta.append(entry)
    indices = [i for entry in meta for i in entry["scene"] + entry["now"]]

    def frame_data(t: int) -> list[Any]:
        data = []
        for scene in scenes:
            data += [go.Scatter3d(**state) for state in scene.dynamic_state(t)]
            data += [go.Scatter(**state) for state in _now_state(scene, t)]
        return data

    figure.frames = [
        go.Frame(
            name=str(t), data=frame_data(t), traces=indices, layout={"title": {"text": _title(scenes, t, n_slots)}}
        )
        for t in range(n_slots + 1)
    ]
    _finish_layout(figure, layout, scenes, n_slots, slot, title)
    figure.update_layout(meta={"n_slots": n_slots, "episodes": meta, "dynamic_traces": indices})
    return figure


def _controls(n_slots: int, slot: int) -> dict[str, Any]:
    """Play / pause buttons in a row above the time slider (so that neither covers the other at any width)."""
    step_args = {"mode": "immediate", "frame": {"duration": 0, "redraw": True}, "transition": {"duration": 0}}
    every = max(1, round(n_slots / 20))  # at most about 20 tick labels; the title names the slot
    steps = [
        {"method": "animate", "label": str(t) if t % every == 0 else "", "value": str(t), "args": [[str(t)], step_args]}
        for t in range(n_slots + 1)
    ]
    play = {"frame": {"duration": 200, "redraw": True}, "transition": {"duration": 0}, "fromcurrent": True}
    pause = {"mode": "immediate", "frame": {"duration": 0, "redraw": False}}
    buttons = [
        {"label": "play", "method": "animate", "args": [None, play]},
        {"label": "pause", "method": "animate", "args": [[None], pause]},
    ]
    menu = {"type": "buttons", "showactive": False, "direction": "left", "buttons": buttons}
    menu.update(x=0.0, y=0.0, xanchor="left", yanchor="top", pad={"t": 45})
    slider = {"active": slot, "steps": steps, "currentvalue": {"visible": False}, "pad": {"t": 85}}
    slider.update(x=0.0, len=1.0, y=0.0, yanchor="top")
    return {"sliders": [slider], "updatemenus": [menu]}


def _finish_layout(
    figure: Any, layout: _Layout, scenes: Sequence[EpisodeScene], n_slots: int, slot: int, title: str | None
) -> None:
    spans = np.array(scene_ranges([s.episode for s in scenes]), dtype=float)
    aspect = (spans[:, 1] - spans[:, 0]) / (spans[:, 1] - spans[:, 0]).max()
    figure.update_scenes(
        xaxis={"title": {"text": "x (m)"}, "range": list(spans[0])},
        yaxis={"title": {"text": "y (m)"}, "range": list(spans[1])},
        zaxis={"title": {"text": "z (m)"}, "range": list(spans[2])},
        aspectmode="manual",
        aspectratio=dict(zip("xyz", aspect.tolist())),
        camera={"eye": {"x": 0.85, "y": -1.05, "z": 0.55}},
    )
    figure.update_layout(
        title={"text": _title(scenes, slot, n_slots), "x": 0.01, "y": 1.0, "yref": "container", "yanchor": "top"},
        height=1150,
        margin={"l": 50, "r": 150, "t": 90 + 18 * (layout.n - 1), "b": 150},
        title_pad={"t": 10},
        legend={"x": 1.01, "y": 1.0, "yanchor": "top", "font": {"size": 10}, "maxheight": 0.42},
        hovermode="closest",
        **_controls(n_slots, slot),
    )
    figure.update_xaxes(range=[-0.5, n_slots + 0.5], matches="x")
    figure.layout.xaxis.matches = None  # the first slot axis is the one the others follow
    figure.update_xaxes(title_text="slot", row=4)
    figure.update_yaxes(title_text="UAV", row=4)
    figure.update_yaxes(range=[-0.05, 1.05], **layout.cell(3, "right"))
    figure.add_hline(y=0.0, line={"color": "#888", "width": 1, "dash": "dot"}, **layout.cell(3, "left"))
    energy_axes = figure.get_subplot(**layout.cell(3, "left"))
    figure.add_annotation(
        text="why below 0? (hover)",
        hovertext=NEGATIVE_ENERGY,
        xref=f"{energy_axes.xaxis.plotly_name.replace('axis', '')} domain",
        yref=f"{energy_axes.yaxis.plotly_name.replace('axis', '')} domain",
        x=1.0,
        y=1.0,
        xanchor="right",
        yanchor="top",
        showarrow=False,
        font={"size": 10, "color": "#555"},
        bgcolor="rgba(255,255,255,0.8)",
        bordercolor="#bbb",
    )
    if title:
        figure.add_annotation(text=title, xref="paper", yref="paper", x=0.0, y=1.0, yshift=40, showarrow=False)
        figure.layout.annotations[-1].update(xanchor="left", yanchor="bottom", font={"color": "#555"})


def episode_figure(episode: Episode, title: str | None = None, slot: int = 0) -> Any:
    """:func:`episodes_figure` of one episode."""
    return episodes_figure([episode], title=title, slot=slot)


def write_episodes_html(
    episodes: Sequence[Episode | str | Path],
    path: str | Path,
    names: Sequence[str] | None = None,
    title: str | None = None,
    plotlyjs: str = "inline",
) -> Path:
    """Write the viewer page of ``episodes`` (:class:`Episode` s or saved files) to ``path``; returns it.

    :param plotlyjs: a key of :data:`PLOTLYJS`: ``"inline"`` (self-contained), ``"directory"`` (plotly.min.js
        beside the page, written once) or ``"cdn"``.
    """
    if plotlyjs not in PLOTLYJS:
        raise ValueError(f"plotlyjs must be one of {list(PLOTLYJS)}, got {plotlyjs!r}")
    loaded = [e if isinstance(e, Episode) else Episode.load(e) for e in episodes]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure = episodes_figure(loaded, names=names, title=title)
    figure.write_html(
        str(path),
        include_plotlyjs=PLOTLYJS[plotlyjs],
        full_html=True,
        auto_play=False,
        div_id=DIV_ID,
        config={"displaylogo": False, "responsive": True},
    )
    return path


def write_episode_html(
    episode: Episode | str | Path, path: str | Path, title: str | None = None, plotlyjs: str = "inline"
) -> Path:
    """:func:`write_episodes_html` of one episode."""
    return write_episodes_html([episode], path, title=title, plotlyjs=plotlyjs)


def _describe(path: Path, episode: Episode) -> str:
    """The file's name, label, policy and seed."""
    meta = episode.metadata
    parts = [str(meta[key]) for key in ("label", "policy") if meta.get(key)]
    if meta.get("seed") is not None:
        parts.append(f"env seed {meta['seed']}")
    return ", ".join([path.name, *parts])


def main(argv: Sequence[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(
        prog="python -m star_ris_uvaa.view", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("episodes", type=Path, nargs="+", help="saved episodes (.npz files of star_ris_uvaa.episode)")
    parser.add_argument("-o", "--out", type=Path, help="the HTML file (default for one episode: its name with .html)")
    parser.add_argument("--names", nargs="+", help="one name per episode (default: file name, label, policy, seed)")
    parser.add_argument("--title", help="a line above the figure")
    parser.add_argument("--plotlyjs", choices=list(PLOTLYJS), default="inline", help="how the page gets plotly.js")
    args = parser.parse_args(argv)
    if args.out is None and len(args.episodes) > 1:
        parser.error("several episodes: name the page with --out PAGE.html")
    if args.names is not None and len(args.names) != len(args.episodes):
        parser.error(f"--names: {len(args.names)} names for {len(args.episodes)} episodes")
    episodes = [Episode.load(path) for path in args.episodes]
    names = args.names or [_describe(path, e) for path, e in zip(args.episodes, episodes)]
    out = args.out or args.episodes[0].with_suffix(".html")
    out = write_episodes_html(episodes, out, names=names, title=args.title, plotlyjs=args.plotlyjs)
    shape = ", ".join(f"{e.n_slots} slots x {e.n_uavs} UAVs" for e in episodes)
    print(f"wrote {out} ({len(episodes)} episode(s): {shape}; plotly.js {args.plotlyjs})")
    return out


if __name__ == "__main__":
    main()
