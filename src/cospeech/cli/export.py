"""``cospeech export``: a checkpoint's network for other runtimes (ONNX)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from cospeech.cli.base import Subparsers
from cospeech.errors import OutputError, UsageError

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """The ``export`` command."""
    p = sub.add_parser(
        "export",
        help="export a checkpoint's network for other runtimes (ONNX)",
        description="Writes a Tacotron2-family checkpoint (the preset, realtime) as ONNX: "
        "encoder.onnx, decoder_step.onnx (one step, its state in and out, on the attention "
        "window), postnet.onnx, and beside them cospeech.json and arrays.npz (the feature "
        "pipeline and statistics, the representation and skeleton, the window rule), so a "
        "runtime without PyTorch can use them; cospeech.onnx.OnnxGenerator runs them. Needs "
        "the onnx extra: pip install 'cospeech[onnx]'.",
    )
    p.add_argument("--checkpoint", required=True, help="the .ckpt file")
    p.add_argument("--format", choices=["onnx"], default="onnx", help="(default: %(default)s)")
    p.add_argument("-o", "--out", required=True, help="output folder (created)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech export``; returns the exit status."""
    from cospeech.checkpoint import local_path

    local_path(args.checkpoint, "--checkpoint")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"-o/--out {out}: is a file; expected a folder (created if missing)")
    try:
        import onnx  # noqa: F401
        import onnxscript  # noqa: F401
    except ImportError:
        raise UsageError(
            "--format onnx needs the onnx extra: pip install 'cospeech[onnx]'"
        ) from None
    from cospeech.onnx import export_onnx

    start = time.perf_counter()
    meta = export_onnx(args.checkpoint, out)
    files = sorted(p.name for p in out.iterdir() if p.suffix in (".onnx", ".json", ".npz"))
    window = meta["window"]
    print(
        f"exported the {meta['family']} network to {out} in {time.perf_counter() - start:.0f} s: "
        f"{', '.join(files)}; attention window [t - {window['behind']}, t + {window['ahead']}]"
    )
    return 0
