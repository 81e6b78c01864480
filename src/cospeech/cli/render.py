"""``cospeech render``: stick-figure previews of BVH."""

from __future__ import annotations

import argparse
from pathlib import Path

from cospeech.cli.base import Subparsers
from cospeech.errors import UsageError
from cospeech.options import count, output_file, real

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """The ``render`` command."""
    p = sub.add_parser(
        "render",
        help="stick-figure preview of BVH: PNG sheet, GIF, or MP4 with the speech",
        description="Renders one or more BVH files side by side (e.g. generated and natural) as "
        "stick figures from the front and the side, headless. The output's suffix picks the "
        "format: .png (a contact sheet), .gif, .mp4 (with --audio muxed in).",
    )
    p.add_argument("motions", nargs="+", help="BVH files, one column each")
    p.add_argument("-o", "--out", required=True, help="output .png, .gif or .mp4")
    p.add_argument("--titles", nargs="+", help="a title per file (default: file stems)")
    p.add_argument("--audio", help="speech to mux into an MP4")
    p.add_argument(
        "--views", nargs="+", default=["front", "side"], choices=["front", "side", "top"]
    )
    p.add_argument("--start", type=real(0, 1e6), default=0.0, help="first second shown")
    p.add_argument(
        "--duration", type=real(0, 1e6, low_open=True), help="seconds shown (default: to the end)"
    )
    p.add_argument("--panel", type=count(32, 4096), help="pixels per panel (360; 240 for PNG)")
    p.add_argument("--frames", type=count(1, 1000), default=8, help="poses on a PNG sheet")
    p.add_argument(
        "--gif-fps", type=real(0, 120, low_open=True), default=15.0, help="GIF frame rate"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech render``; returns the exit status."""
    from cospeech.render import render_motion
    from cospeech.render.preview import FORMATS

    if Path(args.out).suffix.lower() not in FORMATS:
        raise UsageError(f"-o/--out {args.out}: expected a {', '.join(FORMATS)} file")
    output_file(args.out, "-o/--out")
    result = render_motion(
        args.out,
        args.motions,
        titles=args.titles,
        audio=args.audio,
        views=args.views,
        start=args.start,
        duration=args.duration,
        panel=args.panel,
        sheet_frames=args.frames,
        gif_fps=args.gif_fps,
    )
    h, w = result.size
    print(f"wrote {result.path}: {result.frames} frames, {w}x{h}")
    return 0
