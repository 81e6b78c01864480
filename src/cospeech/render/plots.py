"""Plots of an evaluation: speed histograms and per-joint values (``cospeech evaluate --plots``)."""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np

from cospeech.atomic import atomic_path
from cospeech.errors import ConfigError
from cospeech.metrics.evaluate import EvaluationReport

__all__ = ["plot_report"]


def plot_report(report: EvaluationReport, folder: str | PathLike[str]) -> list[Path]:
    """Writes ``speed_histogram.png`` and one ``per_joint_<metric>.png`` per per-joint metric.

    Returns:
        The files written.
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise ConfigError("plots need matplotlib: pip install 'cospeech[render]'") from None
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []

    def save(fig: Figure, name: str) -> None:
        FigureCanvasAgg(fig)
        fig.tight_layout()
        path = folder / name
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=100)
        written.append(path)

    h = report.histograms
    if h:
        edges = np.asarray(h["edges"])
        centres, width = (edges[:-1] + edges[1:]) / 2, edges[1] - edges[0]
        fig = Figure(figsize=(7, 3.5))
        ax = fig.add_subplot()
        for side, colour in (("natural", "#3a3a3a"), ("generated", "#1f5fa8")):
            ax.bar(centres, h[side], width=width, alpha=0.55, color=colour, label=side)
        used = np.flatnonzero(np.add(h["natural"], h["generated"]) > 0)
        ax.set_xlim(0, edges[used[-1] + 1] if len(used) else edges[-1])
        ax.set_yscale("log")  # still joints put most frames in the first bin
        if report.settings.get("protocol") == "genea2022":  # calc_histogram.py's Total
            ax.set_xlabel("speed (cm/s; faster values dropped, as calc_histogram.py)")
            ax.set_ylabel("fraction of values (pooled)")
        else:
            ax.set_xlabel("joint speed (units/s; last bin: all faster)")
            ax.set_ylabel("fraction of frames (mean over joints)")
        d = report.metrics.get("hellinger (speed)", {}).get("generated")
        ax.set_title(f"speed histograms, Hellinger {d.mean:.3f}" if d else "speed histograms")
        ax.legend()
        save(fig, "speed_histogram.png")
    for metric, values in report.per_joint.items():
        fig = Figure(figsize=(max(6, 0.28 * len(values)), 3.8))
        ax = fig.add_subplot()
        ax.bar(range(len(values)), list(values.values()), color="#1f5fa8")
        ax.set_xticks(range(len(values)), list(values), rotation=90, fontsize=7)
        ax.set_ylabel(metric)
        ax.set_title(f"{metric} per joint")
        slug = "".join(c if c.isalnum() else "_" for c in metric.split(" (")[0]).strip("_")
        save(fig, f"per_joint_{slug}.png")
    return written
