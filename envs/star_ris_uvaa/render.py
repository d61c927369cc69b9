"""Frames of the scene for ``render_mode="rgb_array"`` and ``"human"`` (both env views).

A frame (``(512, 640, 3)`` uint8) has a header with the slot, the sum rate and the two users' rates and
the STAR-RIS energy split, over two panels that share the y axis (the STAR-RIS normal):

- top view (x up, y right): flight box, the users' regions, the STAR-RIS, UAVs (darker = larger
  excitation weight ``I_m``), users K (blue) and J (orange);
- side view (z up, y right): the flight altitudes, the ground, the same objects;

in both, the beam from the swarm's centre to the STAR-RIS (gold) and from the STAR-RIS to K (reflected,
blue) and J (transmitted, orange), each as wide as its share of the energy split. Frames are drawn with
Pillow (imported on first use; the physics imports without it) on a cached background
(``benchmarks/bench_render.py`` measures a frame against a slot). ``"human"`` shows the frames in a
matplotlib window, paced at ``render_fps``; with a non-interactive backend (no display) it warns once and
draws nothing.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from .episode import SceneGeometry
from .extras import require
from .render_layout import FrameAxes, free_spot

__all__ = ["FRAME_SIZE", "RENDER_FPS", "RENDER_MODES", "SceneFrame", "SceneRenderer", "SceneView", "check_render_mode"]

RENDER_MODES = ("human", "rgb_array")
#: Frames per second of videos and of the human window (a slot is 1 s of simulated time by default).
RENDER_FPS = 5
#: (width, height) of a frame in pixels; multiples of 16 so that video encoders keep the size.
FRAME_SIZE = (640, 512)

_WHITE, _GREY, _DARK = (255, 255, 255), (150, 150, 150), (40, 40, 40)
_BLUE, _ORANGE, _GOLD = (31, 119, 180), (255, 127, 14), (214, 162, 0)
_LIGHT_BLUE, _LIGHT_ORANGE, _BOX = (222, 235, 247), (254, 230, 206), (245, 245, 245)
#: Half size (px) of a UAV disc and of a user square.
_MARKER = 5


def check_render_mode(render_mode: str | None) -> str | None:
    """``render_mode`` if it is None or one of :data:`RENDER_MODES`; ``ValueError`` otherwise."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode must be None or one of {list(RENDER_MODES)}, got {render_mode!r}")
    return render_mode


@dataclass(frozen=True)
class SceneFrame:
    """What one frame shows: positions (m) and, after a step, the slot's rates (bit/s) and split."""

    slot: int
    uav_positions: np.ndarray
    user_positions: np.ndarray
    excitation: np.ndarray | None = None
    rate_bps: float | None = None
    rate_k_bps: float | None = None
    rate_j_bps: float | None = None
    reflection_split: float | None = None


class _GlyphText:
    """Text from cached glyph masks: one Pillow ``paste`` per string instead of a FreeType layout for every
    frame. No kerning, which a status line does not need."""

    def __init__(self, font: Any) -> None:
        self.font = font
        ascent, descent = font.getmetrics()
        self.height = int(ascent + descent)
        self._glyphs: dict[str, np.ndarray] = {}

    def _glyph(self, char: str) -> np.ndarray:
        glyph = self._glyphs.get(char)
        if glyph is None:
            image_module, draw_module = require("PIL.Image", "render"), require("PIL.ImageDraw", "render")
            width = max(1, round(self.font.getlength(char)))
            image = image_module.new("L", (width, self.height), 0)
            draw_module.Draw(image).text((0, 0), char, fill=255, font=self.font)
            glyph = self._glyphs[char] = np.asarray(image)
        return glyph

    def width(self, text: str) -> int:
        """Width of ``text`` in pixels."""
        return sum(self._glyph(c).shape[1] for c in text)

    def paste(self, image: Any, xy: tuple[float, float], text: str, colour: tuple[int, int, int]) -> None:
        glyphs = np.ascontiguousarray(np.concatenate([self._glyph(c) for c in text], axis=1))
        mask = require("PIL.Image", "render").fromarray(glyphs)
        image.paste(colour, (round(xy[0]), round(xy[1])), mask)


class SceneRenderer:
    """Draws :class:`SceneFrame` s of one scene as RGB arrays.

    :param geometry: the scene.
    :param n_uavs: UAVs in the swarm.
    :param size: (width, height) in pixels.
    """

    def __init__(self, geometry: SceneGeometry, n_uavs: int, size: tuple[int, int] = FRAME_SIZE) -> None:
        self.geometry, self.n_uavs, self.size = geometry, n_uavs, size
        self._axes = FrameAxes(geometry, size)
        self._background: Any = None
        self._fonts: Any = None
        self._text: Any = None

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_background": None, "_fonts": None, "_text": None}  # rebuilt on demand

    def _font(self, index: int) -> Any:
        if self._fonts is None:
            fonts = require("PIL.ImageFont", "render")
            try:
                self._fonts = tuple(fonts.load_default(size=size) for size in (15, 12, 10))
            except TypeError:  # Pillow without FreeType: the bitmap font, one size
                self._fonts = (fonts.load_default(),) * 3
        return self._fonts[index]

    def _glyph_text(self, index: int) -> _GlyphText:
        if self._text is None:
            self._text = tuple(_GlyphText(self._font(i)) for i in range(3))
        return self._text[index]

    def _draw_background(self) -> Any:
        """The static part: boxes, regions, ground, the STAR-RIS plane, panel titles, ticks, scale bar, legend."""
        g, a = self.geometry, self._axes
        image = require("PIL.Image", "render").new("RGB", self.size, _WHITE)
        draw = require("PIL.ImageDraw", "render").Draw(image)
        (u0, v0), (u1, v1) = a.top(g.area_low[0], g.area_low[1]), a.top(g.area_high[0], g.area_high[1])
        (s0, w0), (s1, w1) = a.side(g.area_low[1], g.area_low[2]), a.side(g.area_high[1], g.area_high[2])
        boxes = ([min(u0, u1), min(v0, v1), max(u0, u1), max(v0, v1)], [s0, min(w0, w1), s1, max(w0, w1)])
        for box in boxes:
            draw.rectangle(box, fill=_BOX)
        for (low, high), fill in zip(g.user_regions, (_LIGHT_BLUE, _LIGHT_ORANGE)):
            (r0, q0), (r1, q1) = a.top(low[0], low[1]), a.top(high[0], high[1])
            draw.rectangle([min(r0, r1), min(q0, q1), max(r0, r1), max(q0, q1)], fill=fill)
            (p0, t0), (p1, _) = a.side(low[1], 0.0), a.side(high[1], 0.0)
            draw.rectangle([p0, t0 - 3, p1, t0], fill=fill)
        for box in boxes:
            draw.rectangle(box, outline=_GREY, width=1)
        ground = a.side(a.y[0], 0.0)[1]
        draw.line([a.u(a.y[0]), ground, a.u(a.y[1]), ground], fill=(120, 90, 60), width=2)
        ris_u = a.u(g.ris_center[1])
        draw.line([ris_u, a.top_panel[0], ris_u, a.top_panel[1]], fill=(225, 225, 225), width=1)
        draw.line([ris_u, a.side_panel[0], ris_u, ground], fill=(225, 225, 225), width=1)
        small = self._glyph_text(1)
        for panel, name in ((a.top_panel, "top view: x (m) up, y (m) right"), (a.side_panel, "side view: z (m) up")):
            small.paste(image, (a.u(a.y[0]), panel[0] - small.height), name, _GREY)
        label = "STAR-RIS plane"
        where = (min(ris_u + 4, self.size[0] - small.width(label) - 2), a.top_panel[0] - small.height)
        small.paste(image, where, label, _GREY)
        self._draw_ticks(image, draw)
        self._draw_footer(image, draw)
        return image

    def _draw_ticks(self, image: Any, draw: Any) -> None:
        """Tick marks and labels (m): y under the side view, x left of the top view, z left of the side view."""
        a, tiny = self._axes, self._glyph_text(2)
        left = a.u(a.y[0])
        ticks = a.ticks()
        for value, u in ticks["y"]:
            draw.line([u, a.side_panel[1], u, a.side_panel[1] + 3], fill=_DARK)
            text = f"{value:g}"
            tiny.paste(image, (u - tiny.width(text) / 2, a.tick_row), text, _DARK)
        for name in ("x", "z"):
            for value, v in ticks[name]:
                draw.line([left - 3, v, left, v], fill=_DARK)
                text = f"{value:g}"
                tiny.paste(image, (left - 5 - tiny.width(text), v - tiny.height / 2), text, _DARK)

    def _draw_footer(self, image: Any, draw: Any) -> None:
        """The metre scale bar, then a legend of the markers and beams."""
        a, tiny = self._axes, self._glyph_text(2)
        u0, u1, v, metres = a.scale_bar()
        draw.line([u0, v, u1, v], fill=_DARK, width=2)
        for u in (u0, u1):
            draw.line([u, v - 4, u, v + 4], fill=_DARK, width=1)
        text = f"{metres:g} m"
        tiny.paste(image, (u1 + 5, v - tiny.height / 2), text, _DARK)
        u = u1 + 5 + tiny.width(text) + 18
        r = _MARKER - 1
        entries = (
            ("disc", (60, 160, 60), "UAV (darker: larger I_m)"),
            ("square", _BLUE, "K: reflected"),
            ("square", _ORANGE, "J: transmitted"),
            ("line", _GOLD, "beam"),
        )
        for shape, colour, name in entries:
            if shape == "disc":
                draw.ellipse([u, v - r, u + 2 * r, v + r], fill=colour, outline=_DARK)
            elif shape == "square":
                draw.rectangle([u, v - r, u + 2 * r, v + r], fill=colour, outline=_DARK)
            else:
                draw.line([u, v, u + 2 * r, v], fill=colour, width=3)
            tiny.paste(image, (u + 2 * r + 4, v - tiny.height / 2), name, _DARK)
            u += 2 * r + 4 + tiny.width(name) + 14

    def pixels(self, position: Any) -> tuple[tuple[int, int], tuple[int, int]]:
        """Where the world point ``(x, y, z)`` (m) appears: ``(column, row)`` in the top and in the side view."""
        x, y, z = (float(c) for c in position)
        (u0, v0), (u1, v1) = self._axes.top(x, y), self._axes.side(y, z)
        return (round(u0), round(v0)), (round(u1), round(v1))

    @property
    def axes(self) -> FrameAxes:
        """The world-to-pixel maps, ticks and scale bar of the frames."""
        return self._axes

    def boxes(self, scene: SceneFrame) -> dict[str, np.ndarray]:
        """Pixel boxes (left, top, right, bottom) of ``scene``'s markers (UAVs and users in both views and the
        STAR-RIS bars, ``(M, 4)``) and of the user labels K, J (top then side view, ``(4, 4)``), placed beside
        their squares where no marker is."""
        a = self._axes
        uavs, users = np.asarray(scene.uav_positions, dtype=float), np.asarray(scene.user_positions, dtype=float)
        centres = np.concatenate(
            [np.column_stack(a.top(uavs[:, 0], uavs[:, 1])), np.column_stack(a.side(uavs[:, 1], uavs[:, 2]))]
        )
        user_top = np.column_stack(a.top(users[:, 0], users[:, 1]))
        user_side = np.column_stack(a.side(users[:, 1], np.zeros(len(users))))
        centres = np.concatenate([centres, user_top, user_side])
        markers = np.column_stack([centres - _MARKER, centres + _MARKER])
        markers = np.concatenate([markers, self._ris_boxes()])
        text = self._glyph_text(1)
        labels = [
            free_spot((u, v), (text.width(name), text.height), markers)
            for (u, v), name in zip(np.concatenate([user_top, user_side]), "KJKJ")
        ]
        return {"markers": markers, "labels": np.array(labels)}

    def frame(self, scene: SceneFrame) -> np.ndarray:
        """The frame of ``scene``, shape ``(height, width, 3)``, uint8."""
        if self._background is None:
            self._background = self._draw_background()
        g, a = self.geometry, self._axes
        image = self._background.copy()
        draw = require("PIL.ImageDraw", "render").Draw(image)
        uavs, users = np.asarray(scene.uav_positions, dtype=float), np.asarray(scene.user_positions, dtype=float)
        split = 0.5 if scene.reflection_split is None else float(np.clip(scene.reflection_split, 0.0, 1.0))
        ris = np.asarray(g.ris_center, dtype=float)
        centre = uavs.mean(axis=0)
        views = (
            (a.top, (centre[0], centre[1]), (ris[0], ris[1]), [(u[0], u[1]) for u in users]),
            (a.side, (centre[1], centre[2]), (ris[1], ris[2]), [(u[1], 0.0) for u in users]),
        )
        for project, swarm, ris_point, user_points in views:
            start, hub = project(*swarm), project(*ris_point)
            draw.line([*start, *hub], fill=_GOLD, width=4)
            for point, share, colour in zip(user_points, (split, 1.0 - split), (_BLUE, _ORANGE)):
                draw.line([*hub, *project(*point)], fill=colour, width=max(1, round(1 + 7 * share)))
        self._draw_ris(draw, split)
        weights = np.ones(len(uavs)) if scene.excitation is None else np.nan_to_num(scene.excitation, nan=1.0)
        r = _MARKER
        for (x, y, z), weight in zip(uavs, weights):
            shade = int(200 - 170 * float(np.clip(weight, 0.0, 1.0)))
            fill = (shade, 150 + shade // 4, shade)
            for u, v in (a.top(x, y), a.side(y, z)):
                draw.ellipse([u - r, v - r, u + r, v + r], fill=fill, outline=_DARK)
        for (x, y), colour in zip(users, (_BLUE, _ORANGE)):
            for u, v in (a.top(x, y), a.side(y, 0.0)):
                draw.rectangle([u - r, v - r, u + r, v + r], fill=colour, outline=_DARK)
        for box, name, colour in zip(self.boxes(scene)["labels"], "KJKJ", (_BLUE, _ORANGE) * 2):
            draw.rectangle([box[0] - 1, box[1], box[2], box[3] - 1], fill=_WHITE)
            self._glyph_text(1).paste(image, (box[0], box[1]), name, colour)
        self._draw_header(image, scene, split)
        return np.asarray(image)

    def _ris_extent(self) -> tuple[float, tuple[tuple[float, float], tuple[float, float]]]:
        """Column of the STAR-RIS bars and their (top, bottom) rows in the top and the side view (px)."""
        g, a = self.geometry, self._axes
        ris = g.ris_center
        half_w, half_h = max(g.ris_size[0] / 2, 12.0 / a.scale), max(g.ris_size[1] / 2, 12.0 / a.scale)
        top = (float(a.top(ris[0] + half_w, 0)[1]), float(a.top(ris[0] - half_w, 0)[1]))
        side = (float(a.side(0, ris[2] + half_h)[1]), float(a.side(0, ris[2] - half_h)[1]))
        return float(a.u(ris[1])), (top, side)

    def _ris_boxes(self) -> np.ndarray:
        u, rows = self._ris_extent()
        return np.array([[u - 7, v0, u + 6, v1] for v0, v1 in rows])

    def _draw_ris(self, draw: Any, split: float) -> None:
        """The STAR-RIS as a bar (at least 24 px long): its reflecting face (toward K) filled in proportion to
        ``a^R``, its transmitting face (toward J) to ``a^T = 1 - a^R``."""
        u, rows = self._ris_extent()
        for v0, v1 in rows:
            draw.rectangle([u - 7, v0, u + 6, v1], fill=_WHITE, outline=_DARK)
            draw.rectangle([u - 6, v1 - (v1 - v0) * split, u - 1, v1], fill=_BLUE)
            draw.rectangle([u, v1 - (v1 - v0) * (1.0 - split), u + 5, v1], fill=_ORANGE)

    def _draw_header(self, image: Any, scene: SceneFrame, split: float) -> None:
        text = self._glyph_text(0)
        line = f"slot {scene.slot}/{self.geometry.horizon}  -  {self.n_uavs} UAVs  -  "
        if scene.rate_bps is None:
            line += "rates after the first slot"
        else:
            line += (
                f"sum rate {scene.rate_bps / 1e6:.3f} Mbit/s (K {(scene.rate_k_bps or 0.0) / 1e6:.3f}, "
                f"J {(scene.rate_j_bps or 0.0) / 1e6:.3f})"
            )
        text.paste(image, (10, 4), line, _DARK)
        if scene.reflection_split is None:
            share = "not chosen yet"
        else:
            share = f"reflect (to K) {100 * split:.0f}% / transmit (to J) {100 * (1 - split):.0f}%"
        text.paste(image, (10, 23), f"STAR-RIS energy split: {share}", _DARK)


def _interactive_backend() -> bool:
    matplotlib = require("matplotlib", "render")
    backend = str(matplotlib.get_backend()).lower()
    try:
        from matplotlib.backends import BackendFilter, backend_registry

        return backend in backend_registry.list_builtin(BackendFilter.INTERACTIVE)
    except ImportError:  # matplotlib < 3.9
        return backend not in {"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"} and "inline" not in backend


class SceneView:
    """What an env view keeps to render: the renderer, the last slot's info and excitation weights.

    :param config: the scenario.
    :param simulator: the env's :class:`~star_ris_uvaa.core.UvaaSimulator` (positions are read from it).
    :param render_mode: ``"rgb_array"`` or ``"human"``.
    """

    def __init__(self, config: Any, simulator: Any, render_mode: str) -> None:
        self.render_mode = render_mode
        self.simulator = simulator
        self.renderer = SceneRenderer(SceneGeometry.from_config(config), config.n_uavs)
        self._info: dict[str, Any] | None = None
        self._excitation: np.ndarray | None = None
        self._window: Any = None
        self._warned = False

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_window": None}

    def after_reset(self) -> None:
        self._info, self._excitation = None, None
        if self.render_mode == "human":
            self.render()

    def after_step(self, info: dict[str, Any], physical_actions: np.ndarray) -> None:
        self._info = info
        self._excitation = np.clip(np.asarray(physical_actions, dtype=float)[:, 0], 0.0, 1.0)
        if self.render_mode == "human":
            self.render()

    def scene(self) -> SceneFrame:
        """The current state as a :class:`SceneFrame`."""
        sim, info = self.simulator, self._info
        if sim.users is None:
            raise RuntimeError("render() called before reset()")
        if info is None:
            return SceneFrame(sim.slot, sim.positions, sim.users.positions)
        return SceneFrame(
            sim.slot,
            sim.positions,
            sim.users.positions,
            self._excitation,
            info["rate_bps"],
            info["rate_k_bps"],
            info["rate_j_bps"],
            info["ris_reflection_split_mean"],
        )

    def render(self) -> np.ndarray | None:
        frame = self.renderer.frame(self.scene())
        if self.render_mode == "rgb_array":
            return frame
        self._show(frame)
        return None

    def _show(self, frame: np.ndarray) -> None:
        plt = require("matplotlib.pyplot", "render")

        if not _interactive_backend():
            if not self._warned:
                warnings.warn(
                    "render_mode='human' needs an interactive matplotlib backend (a display); none is active, so "
                    "no window is shown (use render_mode='rgb_array' to record frames)",
                    stacklevel=3,
                )
                self._warned = True
            return
        if self._window is None or not plt.fignum_exists(self._window[0].number):
            figure, axes = plt.subplots(figsize=(frame.shape[1] / 100, frame.shape[0] / 100), dpi=100)
            figure.subplots_adjust(0, 0, 1, 1)
            axes.set_axis_off()
            self._window = (figure, axes.imshow(frame))
            plt.show(block=False)
        else:
            self._window[1].set_data(frame)
        self._window[0].canvas.draw_idle()
        plt.pause(1.0 / RENDER_FPS)

    def close(self) -> None:
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None


class SceneRendering:
    """``render`` and ``close`` of both env views, over their ``_scene`` (``None`` without a render mode)."""

    _scene: SceneView | None

    def render(self) -> np.ndarray | None:
        """``"rgb_array"``: the frame of the current slot ``(512, 640, 3)`` uint8; ``"human"``: draw the window."""
        if self._scene is None:
            import gymnasium

            gymnasium.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        return self._scene.render()

    def close(self) -> None:
        """Close the window or figure of the scene, if any."""
        if self._scene is not None:
            self._scene.close()
