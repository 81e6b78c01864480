"""Headless previews: stick figures of motion as PNG contact sheets, GIF and MP4 with speech.

Needs the ``render`` extra (matplotlib, imageio-ffmpeg): ``pip install 'cospeech[render]'``.
"""

from cospeech.render.plots import plot_report
from cospeech.render.preview import RenderResult, render_motion
from cospeech.render.stick import VIEWS, StickRenderer, View
from cospeech.render.video import ffmpeg_executable, tile, write_gif, write_mp4, write_png

__all__ = [
    "VIEWS",
    "RenderResult",
    "StickRenderer",
    "View",
    "ffmpeg_executable",
    "plot_report",
    "render_motion",
    "tile",
    "write_gif",
    "write_mp4",
    "write_png",
]
