"""Stick figures of joint positions, drawn headless with matplotlib's Agg canvas.

One figure holds a grid of panels: a column per motion (e.g. generated | natural), a row per
view (front, side). Each panel is an orthographic projection with bones as one LineCollection,
so a frame is a cheap update of line segments and one canvas draw, not a new plot.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import ConfigError

__all__ = ["VIEWS", "StickRenderer", "View"]


@dataclass(frozen=True)
class View:
    """An orthographic camera: the world axes that map to screen right and screen up."""

    right: tuple[float, float, float]
    up: tuple[float, float, float]

    def project(self, points: NDArray[np.floating]) -> NDArray[np.float64]:
        """``(..., 3)`` world points -> ``(..., 2)`` screen coordinates."""
        basis = np.asarray([self.right, self.up], dtype=np.float64).T  # (3, 2)
        return np.asarray(np.asarray(points, np.float64) @ basis, dtype=np.float64)


#: Views of a Y-up character facing +Z (the GENEA export): front looks at its face (its left on
#: screen right, as in a mirror), side looks at its left side.
VIEWS: dict[str, View] = {
    "front": View(right=(1.0, 0.0, 0.0), up=(0.0, 1.0, 0.0)),
    "side": View(right=(0.0, 0.0, -1.0), up=(0.0, 1.0, 0.0)),
    "top": View(right=(1.0, 0.0, 0.0), up=(0.0, 0.0, -1.0)),
}

_COLOURS = ("#1f5fa8", "#3a3a3a", "#b5452a", "#2c8a4b")


class StickRenderer:
    """Draws frames of one or more motions as stick figures into RGB arrays.

    Args:
        parents: One ``(J,)`` parent array per motion (``-1`` for roots).
        positions: One ``(F, J, 3)`` global-position array per motion; fixes the axis limits, which
            cover every frame so the figure does not jump.
        titles: A title per motion (column).
        views: Names in :data:`VIEWS`, one row each.
        panel: Pixels per panel side; the image is ``(rows * panel, cols * panel)``, even sized.
    """

    def __init__(
        self,
        parents: Sequence[NDArray[np.integer]],
        positions: Sequence[NDArray[np.floating]],
        titles: Sequence[str],
        views: Sequence[str] = ("front", "side"),
        panel: int = 360,
    ) -> None:
        try:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.collections import LineCollection
            from matplotlib.figure import Figure
        except ImportError:
            raise ConfigError(
                "rendering needs matplotlib: pip install 'cospeech[render]'"
            ) from None
        unknown = [v for v in views if v not in VIEWS]
        if unknown or not views:
            raise ConfigError(f"unknown view(s) {unknown}; expected some of {', '.join(VIEWS)}")
        if not (len(parents) == len(positions) == len(titles)) or not parents:
            raise ConfigError(
                "give one parents array, one positions array and one title per motion"
            )
        self.views = [VIEWS[v] for v in views]
        self.bones = []  # (child indices, parent indices) per motion: a bone per non-root joint
        for p in parents:
            child = np.flatnonzero(np.asarray(p) >= 0)
            self.bones.append((child, np.asarray(p)[child]))
        panel -= panel % 2  # H.264 with yuv420p wants even sizes
        self.size = (len(views) * panel, len(parents) * panel)  # (height, width)
        dpi = 100
        fig = Figure(figsize=(self.size[1] / dpi, self.size[0] / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(fig)
        self.figure = fig
        self.collections = []
        for r, (name, view) in enumerate(zip(views, self.views, strict=True)):
            lo, hi = self._bounds(view, positions)
            for c, title in enumerate(titles):
                ax = fig.add_subplot(len(views), len(titles), r * len(titles) + c + 1)
                ax.set_xlim(lo[0], hi[0])
                ax.set_ylim(lo[1], hi[1])
                ax.set_aspect("equal")
                ax.set_xticks([])
                ax.set_yticks([])
                if r == 0:
                    ax.set_title(title, fontsize=10)
                if c == 0:
                    ax.set_ylabel(name, fontsize=9)
                lc = LineCollection([], linewidths=2.5, colors=_COLOURS[c % len(_COLOURS)])
                ax.add_collection(lc)
                self.collections.append((c, view, lc))
        fig.subplots_adjust(left=0.04, right=0.99, bottom=0.02, top=0.92, wspace=0.02, hspace=0.02)
        self.clock = fig.text(0.005, 0.995, "", ha="left", va="top", fontsize=8)

    @staticmethod
    def _bounds(
        view: View, positions: Sequence[NDArray[np.floating]]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pts = np.concatenate([view.project(p).reshape(-1, 2) for p in positions])
        lo, hi = pts.min(0), pts.max(0)
        centre, half = (lo + hi) / 2, max((hi - lo).max() / 2, 1e-6) * 1.08
        return centre - half, centre + half

    def draw(self, poses: Sequence[NDArray[np.floating]], label: str = "") -> NDArray[np.uint8]:
        """One frame: ``poses[i]`` is motion ``i``'s ``(J, 3)`` positions. Returns ``(H, W, 3)``."""
        for c, view, lc in self.collections:
            xy = view.project(poses[c])
            child, parent = self.bones[c]
            lc.set_segments(list(np.stack([xy[parent], xy[child]], axis=1)))
        self.clock.set_text(label)
        self.canvas.draw()  # type: ignore[no-untyped-call]
        rgba = np.asarray(self.canvas.buffer_rgba())  # type: ignore[no-untyped-call]
        return np.ascontiguousarray(rgba[..., :3])
