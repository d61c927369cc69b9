"""Where a frame of :mod:`star_ris_uvaa.render` puts things: the panels' world-to-pixel maps, the axis ticks,
the metre scale bar and the placement of labels beside (never under) the markers.

A frame from top to bottom: the header (two status lines), the top view's title strip, the top view
(x up, y right), the side view's title strip, the side view (z up, y right), the y tick labels, and a
footer with the metre scale bar and the legend. The x and z tick labels sit in the left margin.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .episode import SceneGeometry

__all__ = ["HEADER", "FrameAxes", "free_spot", "nice_step", "overlaps"]

#: Height of the status lines (px).
HEADER = 44
_TITLE_STRIP, _LEFT, _RIGHT, _TICK_ROW, _FOOTER = 14, 38, 10, 14, 20
_NICE = np.array([1, 2, 2.5, 5])


def nice_step(span: float, pixels: float, min_gap_px: float) -> float:
    """The smallest of 1, 2, 2.5, 5 times a power of ten (world units) at least ``min_gap_px`` apart on screen.

    :param span: the world span of the axis (m).
    :param pixels: its length on screen (px).
    :param min_gap_px: the least distance between two ticks (px).
    """
    least = span * min_gap_px / pixels
    power = 10.0 ** np.floor(np.log10(least))
    steps = np.concatenate([_NICE * power, _NICE * power * 10])
    return float(steps[np.argmax(steps >= least)])


def overlaps(box: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Which of ``boxes`` (``(M, 4)``: left, top, right, bottom in px) intersect ``box`` (``(4,)``)."""
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
    return (boxes[:, 0] < box[2]) & (box[0] < boxes[:, 2]) & (boxes[:, 1] < box[3]) & (box[1] < boxes[:, 3])


def free_spot(anchor: tuple[float, float], size: tuple[float, float], taken: np.ndarray, gap: float = 7.0) -> Any:
    """A box of ``size`` (w, h px) beside the marker at ``anchor`` (right, left, above, below, then the diagonals)
    that intersects none of ``taken`` (``(M, 4)``); the first candidate if every one does."""
    (u, v), (w, h) = anchor, size
    lefts = np.array([u + gap, u - gap - w, u - w / 2, u - w / 2, u + gap, u - gap - w, u + gap, u - gap - w])
    tops = np.array([v - h / 2, v - h / 2, v - gap - h, v + gap, v - gap - h, v - gap - h, v + gap, v + gap])
    candidates = np.column_stack([lefts, tops, lefts + w, tops + h])
    for candidate in candidates:
        if not overlaps(candidate, taken).any():
            return candidate
    return candidates[0]


class FrameAxes:
    """World (m) to pixel maps of the two panels, their ticks and the scale bar.

    :param geometry: the scene.
    :param size: (width, height) of the frame in pixels.
    """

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
        usable_w = width - _LEFT - _RIGHT
        usable_h = height - HEADER - 2 * _TITLE_STRIP - _TICK_ROW - _FOOTER
        self.scale = min(usable_w / span_y, usable_h / (span_x + span_z))
        self.left = _LEFT + (usable_w - self.scale * span_y) / 2
        self.top_panel = (HEADER + _TITLE_STRIP, HEADER + _TITLE_STRIP + self.scale * span_x)
        self.side_panel = (self.top_panel[1] + _TITLE_STRIP, self.top_panel[1] + _TITLE_STRIP + self.scale * span_z)
        self.tick_row = self.side_panel[1] + 2
        self.footer = height - _FOOTER + 3

    def u(self, y: Any) -> Any:
        """Horizontal pixel of world y (both panels)."""
        return self.left + (np.asarray(y) - self.y[0]) * self.scale

    def top(self, x: Any, y: Any) -> tuple[Any, Any]:
        """Pixel of world (x, y) in the top view."""
        return self.u(y), self.top_panel[1] - (np.asarray(x) - self.x[0]) * self.scale

    def side(self, y: Any, z: Any) -> tuple[Any, Any]:
        """Pixel of world (y, z) in the side view."""
        return self.u(y), self.side_panel[1] - (np.asarray(z) - self.z[0]) * self.scale

    def ticks(self) -> dict[str, list[tuple[float, float]]]:
        """``(value in m, pixel)`` of the ticks: ``"y"`` (columns, under the side view), ``"x"`` (rows of the top
        view) and ``"z"`` (rows of the side view, from the ground up)."""
        step_y = nice_step(self.y[1] - self.y[0], self.scale * (self.y[1] - self.y[0]), 48.0)
        step_v = nice_step(self.x[1] - self.x[0], self.scale * (self.x[1] - self.x[0]), 18.0)
        step_v = max(step_v, nice_step(self.z[1] - self.z[0], self.scale * (self.z[1] - self.z[0]), 18.0))

        def values(bounds: tuple[float, float], step: float, floor: float | None = None) -> np.ndarray:
            start = np.ceil(max(bounds[0], floor if floor is not None else bounds[0]) / step) * step
            return np.arange(start, bounds[1] + 1e-9, step)

        return {
            "y": [(float(v), float(self.u(v))) for v in values(self.y, step_y)],
            "x": [(float(v), float(self.top(v, self.y[0])[1])) for v in values(self.x, step_v)],
            "z": [(float(v), float(self.side(self.y[0], v)[1])) for v in values(self.z, step_v, floor=0.0)],
        }

    def scale_bar(self) -> tuple[float, float, float, float]:
        """``(left px, right px, row px, length in m)`` of the metre scale bar in the footer (about 100 px long)."""
        metres = nice_step(self.y[1] - self.y[0], self.scale * (self.y[1] - self.y[0]), 70.0)
        left = self.left
        return left, left + metres * self.scale, self.footer + 6, metres
