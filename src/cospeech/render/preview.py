"""``render_motion``: one or two motions side by side, as PNG, GIF or MP4 (chosen by suffix)."""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import ConfigError
from cospeech.motion import Motion, read_bvh
from cospeech.motion.kinematics import joint_positions
from cospeech.motion.resample import resample, same_rate
from cospeech.render.stick import StickRenderer
from cospeech.render.video import tile, write_gif, write_mp4, write_png

__all__ = ["RenderResult", "render_motion"]

FORMATS = (".png", ".gif", ".mp4")


@dataclass(frozen=True)
class RenderResult:
    """What :func:`render_motion` wrote.

    Attributes:
        path: The file.
        frames: Frames in the animation, or poses on the contact sheet.
        size: ``(height, width)`` of a frame (of the whole sheet for PNG).
    """

    path: Path
    frames: int
    size: tuple[int, int]


def render_motion(
    output: str | PathLike[str],
    motions: Sequence[Motion | str | PathLike[str]],
    titles: Sequence[str] | None = None,
    audio: str | PathLike[str] | None = None,
    views: Sequence[str] = ("front", "side"),
    start: float = 0.0,
    duration: float | None = None,
    panel: int | None = None,
    sheet_frames: int = 8,
    sheet_columns: int = 4,
    gif_fps: float = 15.0,
) -> RenderResult:
    """Renders motions as stick figures, side by side, to ``output``.

    The format follows the suffix: ``.mp4`` (every frame, with ``audio`` muxed in from ``start``),
    ``.gif`` (at ``gif_fps``), ``.png`` (a contact sheet of ``sheet_frames`` evenly spaced poses).
    Motions of different lengths are shown for the shortest.

    Args:
        output: The file to write (atomically).
        motions: One or more motions or BVH paths (e.g. generated, natural).
        titles: A title per motion; by default file stems (with their folders when stems
            repeat) or "motion 1", ...
        audio: Speech to mux into an MP4.
        views: Rows of the figure: ``front``, ``side``, ``top``.
        start: First second shown.
        duration: Seconds shown (to the end by default).
        panel: Pixels per panel (default 360 for video, 240 for the sheet).
        sheet_frames: Poses on a PNG sheet.
        sheet_columns: Frames per row of the sheet.
        gif_fps: GIF frame rate (frames are dropped evenly to reach it).

    Raises:
        ConfigError: Unknown format or view, no frames in range, frame rates that differ.
        BVHError: A BVH path is malformed.
    """
    out = Path(output)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise ConfigError(f"{out}: unknown output format; expected one of {', '.join(FORMATS)}")
    if not motions:
        raise ConfigError("render_motion: no motion given")
    loaded = [m if isinstance(m, Motion) else read_bvh(m) for m in motions]
    if titles is None:
        titles = [
            Path(m).stem if not isinstance(m, Motion) else f"motion {i + 1}"
            for i, m in enumerate(motions)
        ]
        if len(set(titles)) < len(titles):  # same stems (generated vs natural): add the folder
            titles = [
                f"{Path(m).parent.name}/{t}" if not isinstance(m, Motion) else t
                for m, t in zip(motions, titles, strict=True)
            ]
    fps = loaded[0].fps
    others = [(t, m.fps) for m, t in zip(loaded, titles, strict=True) if not same_rate(m.fps, fps)]
    if others:  # shown side by side, frame for frame: one clock for all
        warnings.warn(
            f"{len(others)} motion(s) at another rate ({others[0][0]} at {others[0][1]:g} fps) "
            f"resampled to {fps:g} fps, the rate of the first ({titles[0]})",
            stacklevel=2,
        )
        loaded = [m if same_rate(m.fps, fps) else resample(m, fps) for m in loaded]
    first = round(start * fps)
    last = min(m.n_frames for m in loaded)
    if duration is not None:
        last = min(last, first + round(duration * fps))
    if first < 0 or last - first < 1:
        raise ConfigError(
            f"no frames between {start:g} s and {'the end' if duration is None else duration}: "
            f"the motion has {min(m.n_frames for m in loaded)} frames at {fps:g} fps"
        )
    positions = [joint_positions(m)[first:last] for m in loaded]
    parents = [m.skeleton.parents for m in loaded]
    size = panel or (240 if suffix == ".png" else 360)
    renderer = StickRenderer(parents, positions, titles, views, size)

    def frames(indices: Sequence[int]) -> Iterator[NDArray[np.uint8]]:
        for i in indices:
            yield renderer.draw([p[i] for p in positions], f"{(first + i) / fps:6.2f} s")

    n = last - first
    if suffix == ".png":
        picks = np.unique(np.linspace(0, n - 1, min(sheet_frames, n)).round().astype(int))
        sheet = tile(list(frames(picks.tolist())), sheet_columns)
        write_png(sheet, out)
        return RenderResult(out, len(picks), (sheet.shape[0], sheet.shape[1]))
    if suffix == ".gif":
        step = max(fps / gif_fps, 1.0)
        picks = np.unique((np.arange(0, n, step)).astype(int))
        count = write_gif(frames(picks.tolist()), out, fps / step)
        return RenderResult(out, count, renderer.size)
    count = write_mp4(frames(range(n)), out, fps, renderer.size, audio, first / fps, n / fps)
    return RenderResult(out, count, renderer.size)
