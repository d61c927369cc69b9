"""Frames of the scene for ``render_mode="rgb_array"`` and ``"human"`` (both env views).

A frame (``(512, 640, 3)`` uint8) has a header with the slot, the sum rate and the two users' rates and
the STAR-RIS energy split, over two panels that share the y axis (the STAR-RIS normal):

- top view (x up, y right): flight box, the users' regions, the STAR-RIS, UAVs (darker = larger
  excitation weight ``I_m``), users K (blue) and J (orange);
- side view (z up, y right): the flight altitudes, the ground, the same objects;

in both, the beam from the swarm's centre to the STAR-RIS (gold) and from the STAR-RIS to K (reflected,
blue) and J (transmitted, orange), each as wide as its share of the energy split. Frames are drawn with
Pillow (imported on first use; the physics imports without it) on a cached background, so a frame costs
about as much as a slot (``benchmarks/bench_render.py`` prints the ratio). ``"human"`` shows the frames in a
matplotlib window, paced at ``render_fps``; with a non-interactive backend (no display) it warns once and
draws nothing.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from .episode import SceneGeometry

__all__ = ["FRAME_SIZE", "RENDER_FPS", "RENDER_MODES", "SceneFrame", "SceneRenderer", "SceneView", "check_render_mode"]

RENDER_MODES = ("human", "rgb_array")
#: Frames per second of videos and of the human window (a slot is 1 s of simulated time by default).
RENDER_FPS = 5
#: (width, height) of a frame in pixels; multiples of 16 so that video encoders keep the size.
FRAME_SIZE = (640, 512)

_WHITE, _GREY, _DARK = (255, 255, 255), (150, 150, 150), (40, 40, 40)
_BLUE, _ORANGE, _GOLD = (31, 119, 180), (255, 127, 14), (214, 162, 0)
_LIGHT_BLUE, _LIGHT_ORANGE, _BOX = (222, 235, 247), (254, 230, 206), (245, 245, 245)
_HEADER = 44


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


class _Axes:
    """World (m) to pixel maps of the two panels."""

    def __init__(self, geometry: SceneGeometry, size: tuple[int, int]) -> None:
        width, height = size
        regions = np.asarray(geometry.user_regions, dtype=float)
        low, high, ris = np.asarray(geometry.area_low), np.asarray(geometry.area_high), np.asarray(geometry.ris_center)
        xs = [low[0], high[0], ris[0], *regions[:, :, 0].ravel()]
        ys = [low[1], high[1], ris[1], *regions[:, :, 1].ravel()]
        pad_x, pad_y = 0.06 * (max(xs) - min(xs)), 0.04 * (max(ys) - min(ys))
        self.x = (min(xs) - pad_x, max(xs) + pad_x)
        self.y = (min(ys) - pad_y, max(ys) + pad_y)
        self.z = (-0.08 * max(high[2], ris[2]), 1.12 * max(high[2], ris[2]))
        span_y, span_x, span_z = (b - a for a, b in (self.y, self.x, self.z))
        margin, gap = 12, 20
        self.scale = min((width - 2 * margin) / span_y, (height - _HEADER - margin - gap) / (span_x + span_z))
        self.left = (width - self.scale * span_y) / 2
        self.top_panel = (_HEADER, _HEADER + self.scale * span_x)
        self.side_panel = (self.top_panel[1] + gap, self.top_panel[1] + gap + self.scale * span_z)

    def u(self, y: Any) -> Any:
        """Horizontal pixel of world y (both panels)."""
        return self.left + (np.asarray(y) - self.y[0]) * self.scale

    def top(self, x: Any, y: Any) -> tuple[Any, Any]:
        """Pixel of world (x, y) in the top view."""
        return self.u(y), self.top_panel[1] - (np.asarray(x) - self.x[0]) * self.scale

    def side(self, y: Any, z: Any) -> tuple[Any, Any]:
        """Pixel of world (y, z) in the side view."""
        return self.u(y), self.side_panel[1] - (np.asarray(z) - self.z[0]) * self.scale


class _GlyphText:
    """Text from cached glyph masks: one Pillow ``paste`` per string (FreeType layout per frame is slower
    than a whole slot of the simulator). No kerning, which a status line does not need."""

    def __init__(self, font: Any) -> None:
        self.font = font
        ascent, descent = font.getmetrics()
        self.height = int(ascent + descent)
        self._glyphs: dict[str, np.ndarray] = {}

    def _glyph(self, char: str) -> np.ndarray:
        glyph = self._glyphs.get(char)
        if glyph is None:
            from PIL import Image, ImageDraw

            width = max(1, round(self.font.getlength(char)))
            image = Image.new("L", (width, self.height), 0)
            ImageDraw.Draw(image).text((0, 0), char, fill=255, font=self.font)
            glyph = self._glyphs[char] = np.asarray(image)
        return glyph

    def paste(self, image: Any, xy: tuple[float, float], text: str, colour: tuple[int, int, int]) -> None:
        from PIL import Image

        mask = Image.fromarray(np.ascontiguousarray(np.concatenate([self._glyph(c) for c in text], axis=1)))
        image.paste(colour, (round(xy[0]), round(xy[1])), mask)


class SceneRenderer:
    """Draws :class:`SceneFrame` s of one scene as RGB arrays.

    :param geometry: the scene.
    :param n_uavs: UAVs in the swarm.
    :param size: (width, height) in pixels.
    """

    def __init__(self, geometry: SceneGeometry, n_uavs: int, size: tuple[int, int] = FRAME_SIZE) -> None:
        self.geometry, self.n_uavs, self.size = geometry, n_uavs, size
        self._axes = _Axes(geometry, size)
        self._background: Any = None
        self._fonts: Any = None
        self._text: Any = None

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_background": None, "_fonts": None, "_text": None}  # rebuilt on demand

    def _font(self, index: int) -> Any:
        if self._fonts is None:
            from PIL import ImageFont

            try:
                self._fonts = (ImageFont.load_default(size=15), ImageFont.load_default(size=12))
            except TypeError:  # Pillow without FreeType: the bitmap font, one size
                self._fonts = (ImageFont.load_default(),) * 2
        return self._fonts[index]

    def _glyph_text(self, index: int) -> _GlyphText:
        if self._text is None:
            self._text = (_GlyphText(self._font(0)), _GlyphText(self._font(1)))
        return self._text[index]

    def _draw_background(self) -> Any:
        from PIL import Image, ImageDraw

        g, a = self.geometry, self._axes
        image = Image.new("RGB", self.size, _WHITE)
        draw = ImageDraw.Draw(image)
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
        small = self._font(1)
        draw.text((a.u(a.y[0]) + 2, a.top_panel[0] + 2), "top view (x up, y right)", fill=_GREY, font=small)
        draw.text((a.u(a.y[0]) + 2, a.side_panel[0] + 2), "side view (z up, y right)", fill=_GREY, font=small)
        draw.text((ris_u + 4, a.top_panel[0] + 2), "STAR-RIS plane", fill=_GREY, font=small)
        return image

    def pixels(self, position: Any) -> tuple[tuple[int, int], tuple[int, int]]:
        """Where the world point ``(x, y, z)`` (m) appears: ``(column, row)`` in the top and in the side view."""
        x, y, z = (float(c) for c in position)
        (u0, v0), (u1, v1) = self._axes.top(x, y), self._axes.side(y, z)
        return (round(u0), round(v0)), (round(u1), round(v1))

    def frame(self, scene: SceneFrame) -> np.ndarray:
        """The frame of ``scene``, shape ``(height, width, 3)``, uint8."""
        from PIL import ImageDraw

        if self._background is None:
            self._background = self._draw_background()
        g, a = self.geometry, self._axes
        image = self._background.copy()
        draw = ImageDraw.Draw(image)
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
        for (x, y, z), weight in zip(uavs, weights):
            shade = int(200 - 170 * float(np.clip(weight, 0.0, 1.0)))
            fill = (shade, 150 + shade // 4, shade)
            for u, v in (a.top(x, y), a.side(y, z)):
                draw.ellipse([u - 5, v - 5, u + 5, v + 5], fill=fill, outline=_DARK)
        for (x, y), colour, name in zip(users, (_BLUE, _ORANGE), "KJ"):
            for u, v in (a.top(x, y), a.side(y, 0.0)):
                draw.rectangle([u - 5, v - 5, u + 5, v + 5], fill=colour, outline=_DARK)
                self._glyph_text(1).paste(image, (u + 7, v - 8), name, colour)
        self._draw_header(image, scene, split)
        return np.asarray(image)

    def _draw_ris(self, draw: Any, split: float) -> None:
        """The STAR-RIS as a bar (at least 24 px long): its reflecting face (toward K) filled in proportion to
        ``a^R``, its transmitting face (toward J) to ``a^T = 1 - a^R``."""
        g, a = self.geometry, self._axes
        ris = g.ris_center
        half_w, half_h = max(g.ris_size[0] / 2, 12.0 / a.scale), max(g.ris_size[1] / 2, 12.0 / a.scale)
        u = a.u(ris[1])
        for v0, v1 in (
            (a.top(ris[0] + half_w, 0)[1], a.top(ris[0] - half_w, 0)[1]),
            (a.side(0, ris[2] + half_h)[1], a.side(0, ris[2] - half_h)[1]),
        ):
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
    import matplotlib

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
        import matplotlib.pyplot as plt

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
