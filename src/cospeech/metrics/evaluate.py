"""Score a set of generated motions against natural motion: every metric, one report.

:func:`evaluate` works on positions already loaded; :func:`evaluate_folders` reads two folders of
BVH (and optionally the speech) and is what ``cospeech evaluate`` runs. Clips pair up by file stem
for the paired metrics (per-joint error); the distribution metrics use every clip of each side.
"""

from __future__ import annotations

import csv
import json
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cospeech.atomic import atomic_path
from cospeech.errors import ConfigError, InputFileError
from cospeech.metrics.beats import audio_onsets, beat_consistency, motion_beats
from cospeech.metrics.diversity import average_pairwise_distance, joint_mae, l1_diversity
from cospeech.metrics.fgd import FGDModel, file_digest
from cospeech.metrics.genea2022 import (
    FPS,
    GENEA2022_EVALUATION_JOINTS,
    HISTOGRAM_WIDTH,
    cca_scores,
    pooled_histogram,
    script_hellinger,
)
from cospeech.metrics.histogram import hellinger_distance, speed_histograms
from cospeech.metrics.kinematic import average_acceleration, average_jerk, mean_std
from cospeech.metrics.positions import (
    PositionSequence,
    check_protocol,
    joint_difference,
    load_folder,
)

__all__ = ["EvaluationReport", "Stat", "evaluate", "evaluate_folders", "fgd_provenance"]


@dataclass(frozen=True)
class Stat:
    """A metric's value over a set: mean, population std (nan for one value), count."""

    mean: float
    std: float
    n: int

    @classmethod
    def of(cls, values: Sequence[float]) -> Stat:
        """The statistic of ``values``, ignoring nans."""
        kept = [v for v in values if not math.isnan(v)]
        if not kept:
            return cls(float("nan"), float("nan"), 0)
        m, s = mean_std(kept)
        return cls(m, s if len(kept) > 1 else float("nan"), len(kept))

    def format(self, digits: int = 4) -> str:
        """``mean ± std`` with ``digits`` significant digits, ``-`` when empty."""
        if self.n == 0:
            return "-"
        if math.isnan(self.std):
            return f"{self.mean:.{digits}g}"
        return f"{self.mean:.{digits}g} ± {self.std:.3g}"


@dataclass
class EvaluationReport:
    """The scores of one evaluation.

    Attributes:
        metrics: ``{metric: {"generated": Stat, "natural": Stat}}``; comparison metrics (those
            of generated *against* natural) have only ``"generated"``.
        clips: ``{metric: {clip: value}}`` per-clip values of the per-clip metrics.
        per_joint: ``{metric: {joint: value}}`` for the per-joint metrics.
        histograms: ``{"edges", "generated", "natural"}`` speed histograms pooled over joints.
        settings: What was evaluated and how (folders, joints, fps, FGD models...).
    """

    metrics: dict[str, dict[str, Stat]] = field(default_factory=dict)
    clips: dict[str, dict[str, float]] = field(default_factory=dict)
    per_joint: dict[str, dict[str, float]] = field(default_factory=dict)
    histograms: dict[str, list[float]] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)

    def table(self) -> str:
        """A plain-text table: one row per metric, generated and natural columns."""
        rows = [("metric", "generated", "natural")]
        for name, sides in self.metrics.items():
            # CCA lives near 1 (0.99996 and 1 differ): more digits, or every value prints as 1.
            digits = 10 if name.startswith("cca") else 4
            nat = sides.get("natural")
            rows.append(
                (
                    name,
                    sides["generated"].format(digits),
                    "" if nat is None else nat.format(digits),
                )
            )
        widths = [max(len(r[i]) for r in rows) for i in range(3)]
        lines = [
            "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows
        ]
        lines.insert(1, "  ".join("-" * w for w in widths))
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """Plain values (nan as None), for JSON."""

        def stat(s: Stat) -> dict[str, float | int | None]:
            return {
                "mean": None if math.isnan(s.mean) else s.mean,
                "std": None if math.isnan(s.std) else s.std,
                "n": s.n,
            }

        return {
            "metrics": {
                m: {side: stat(s) for side, s in sides.items()} for m, sides in self.metrics.items()
            },
            "clips": self.clips,
            "per_joint": self.per_joint,
            "histograms": self.histograms,
            "settings": self.settings,
        }

    def write_json(self, path: str | PathLike[str]) -> None:
        """Writes :meth:`to_dict` as JSON (atomically)."""
        with atomic_path(path) as tmp:
            tmp.write_text(json.dumps(self.to_dict(), indent=2, allow_nan=False, default=str))

    def write_csv(self, path: str | PathLike[str]) -> None:
        """Writes one row per metric and side: ``metric,set,mean,std,n`` (atomically)."""
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["metric", "set", "mean", "std", "n"])
            for name, sides in self.metrics.items():
                for side, s in sides.items():
                    w.writerow([name, side, _num(s.mean), _num(s.std), s.n])


def _num(x: float) -> str:
    return "" if math.isnan(x) else repr(x)


def _check_same_joints(
    generated: Sequence[PositionSequence],
    natural: Sequence[PositionSequence],
    protocol: str,
    folders: tuple[str, str] = ("generated", "natural"),
) -> None:
    """Every clip has the reference's joints in its order, its rate, and frames for a jerk."""
    ref = natural[0]
    where = {id(s): folders[0] for s in generated} | {id(s): folders[1] for s in natural}

    def named(s: PositionSequence) -> str:
        return f"clip {s.name!r} of {where[id(s)]}"

    hint = "" if protocol != "default" else " (or choose a shared joint set with --joints)"
    for s in [*generated, *natural]:
        if s.joints != ref.joints:
            what = joint_difference(s.joints, ref.joints)
            raise InputFileError(
                f"{named(s)} {what}, against {named(ref)}; expected the same joints in the "
                f"same order everywhere{hint}"
            )
        if abs(s.fps - ref.fps) > 1e-6:
            raise InputFileError(
                f"{named(s)} is at {s.fps:g} fps, {named(ref)} at {ref.fps:g}; expected one rate"
            )
        if s.n_frames < 4:
            raise InputFileError(
                f"{named(s)} has {s.n_frames} frame(s); the jerk needs 4 or more"
                + (
                    " (the genea2022 protocol drops the last frame)"
                    if protocol != "default"
                    else ""
                )
            )


def evaluate(
    generated: Sequence[PositionSequence],
    natural: Sequence[PositionSequence],
    audio: dict[str, NDArray[np.float64]] | None = None,
    fgd_models: Sequence[tuple[str, FGDModel]] = (),
    bin_width: float | None = None,
    max_speed: float | None = None,
    diversity_window: int = 30,
    protocol: str = "default",
    folders: tuple[str, str] = ("generated", "natural"),
) -> EvaluationReport:
    """Every metric of ``generated`` against ``natural``.

    Args:
        generated: Generated clips' positions.
        natural: Natural clips' positions (the same joints).
        audio: ``{clip: onset times (s)}`` for beat consistency; clips without are skipped.
        fgd_models: ``(label, model)`` pairs; each gives one FGD row.
        bin_width: Speed histogram bin width, units/s (default 2.5; ``"default"`` only).
        max_speed: Speed histogram last edge, units/s (default 250; ``"default"`` only).
        diversity_window: Frames per window of the diversity metrics.
        protocol: ``"default"``, or ``"genea2022"`` for positions from
            ``load_positions(..., protocol="genea2022")``: jerk and acceleration, velocity and
            acceleration histograms with their Hellinger distances, and CCA as GENEA 2022's
            official scripts compute them (:mod:`cospeech.metrics.genea2022`).
        folders: How messages name the two sides (their folders, for ``evaluate_folders``).

    Raises:
        ConfigError: Unknown protocol, or a histogram option given with ``"genea2022"``.
        InputFileError: The clips' joints or rates differ, or do not suit the protocol.
    """
    check_protocol(protocol, None)
    given = [n for n, v in (("bin_width", bin_width), ("max_speed", max_speed)) if v is not None]
    if protocol == "genea2022" and given:
        raise ConfigError(
            f"{', '.join(given)}: the genea2022 protocol fixes its histograms "
            f"(np.arange(0, 49 + {HISTOGRAM_WIDTH}, {HISTOGRAM_WIDTH}), as calc_histogram.py); "
            "leave them unset"
        )
    if not generated or not natural:
        raise ValueError("evaluate needs at least one generated and one natural clip")
    _check_same_joints(generated, natural, protocol, folders)
    fps = natural[0].fps
    if protocol == "genea2022" and (
        set(natural[0].joints) != GENEA2022_EVALUATION_JOINTS or abs(fps - FPS) > 1e-9
    ):
        raise InputFileError(
            f"clip {natural[0].name!r} has {len(natural[0].joints)} joints at {fps:g} fps; the "
            "genea2022 protocol scores the 58 joints at 30 fps that "
            "load_positions(..., protocol='genea2022') gives"
        )
    sets = {"generated": generated, "natural": natural}
    positions = {side: [s.positions for s in seqs] for side, seqs in sets.items()}
    report = EvaluationReport()
    report.settings = {"fps": fps, "joints": list(natural[0].joints), "protocol": protocol}

    def per_clip(name: str, score: Callable[[PositionSequence], float | None]) -> None:
        # A per-clip metric on both sides; clips it gives None for are left out.
        report.metrics[name] = {}
        for side, seqs in sets.items():
            scored = {s.name: score(s) for s in seqs}
            values = {k: v for k, v in scored.items() if v is not None}
            report.metrics[name][side] = Stat.of(list(values.values()))
            report.clips[f"{name} [{side}]"] = values

    per_clip("jerk (units/s^3)", lambda s: average_jerk(s.positions, fps))
    per_clip("acceleration (units/s^2)", lambda s: average_acceleration(s.positions, fps))

    if protocol == "genea2022":
        _genea2022_distances(report, positions)
    else:
        width = 2.5 if bin_width is None else bin_width
        top = 250.0 if max_speed is None else max_speed
        if top / width < 2:
            raise ConfigError(
                f"max_speed {top:g} / bin_width {width:g} makes {top / width:.3g} speed bins; "
                "expected 2 or more (one bin puts every frame in it: a distance of 0)"
            )
        hist_g, edges = speed_histograms(positions["generated"], fps, width, top)
        hist_n, _ = speed_histograms(positions["natural"], fps, width, top)
        per_joint = hellinger_distance(hist_g, hist_n)
        report.metrics["hellinger (speed)"] = {"generated": Stat.of(per_joint.tolist())}
        report.per_joint["hellinger (speed)"] = dict(
            zip(natural[0].joints, per_joint.tolist(), strict=True)
        )
        report.histograms = {
            "edges": edges.tolist(),
            "generated": hist_g.mean(0).tolist(),
            "natural": hist_n.mean(0).tolist(),
        }

    for label, model in fgd_models:
        if abs(model.fps - fps) > 1e-6:
            raise InputFileError(
                f"FGD model {label!r} was trained on {model.fps:g}-fps motion, the clips are at "
                f"{fps:g} fps; expected the same rate (its windows are {model.window} frames)"
            )
        if model.protocol != protocol:
            raise InputFileError(
                f"FGD model {label!r} was trained on {model.protocol!r}-protocol positions, the "
                f"evaluation uses {protocol!r}; expected the same (train it with --protocol "
                f"{protocol})"
            )
        if model.joints != natural[0].joints:
            raise InputFileError(
                f"FGD model {label!r} was trained on {len(model.joints)} joints, the motion has "
                f"{len(natural[0].joints)}; expected the same joint set (see --joints)"
            )
        short = [s.name for s in [*generated, *natural] if s.n_frames < model.window]
        if short:
            warnings.warn(
                f"FGD model {label!r}: {len(short)} clip(s) shorter than its {model.window}-frame "
                f"window give it nothing ({', '.join(short[:3])}"
                f"{' ...' if len(short) > 3 else ''})",
                stacklevel=2,
            )
        try:
            fgd = model.distance(positions["generated"], positions["natural"])
        except ValueError as exc:  # fewer than two windows on a side: the clips are too short
            raise InputFileError(
                f"FGD model {label!r}: {exc}; its windows are {model.window} frames, so it needs "
                "clips at least that long"
            ) from None
        report.metrics[f"fgd ({label}, {model.window} fr)"] = {"generated": Stat(fgd, math.nan, 1)}

    if audio:
        per_clip(
            "beat consistency",
            lambda s: (
                beat_consistency(audio[s.name], motion_beats(s.positions, fps))
                if s.name in audio
                else None
            ),
        )

    for name, spread in (("l1 diversity", l1_diversity), ("apd", average_pairwise_distance)):
        report.metrics[name] = {
            side: Stat(spread(seqs, diversity_window), math.nan, 1)
            for side, seqs in positions.items()
        }

    by_name = {s.name: s for s in natural}
    pairs = [(g, by_name[g.name]) for g in generated if g.name in by_name]
    if len(pairs) < len(generated):
        alone = [g.name for g in generated if g.name not in by_name]
        paired = "joint mae, cca" if protocol == "genea2022" else "joint mae"
        warnings.warn(
            f"{len(alone)} of {len(generated)} generated clip(s) have no natural clip of the same "
            f"stem ({', '.join(alone[:3])}{' ...' if len(alone) > 3 else ''}); the paired "
            f"metrics ({paired}) use {len(pairs)} pair(s)",
            stacklevel=2,
        )
    if pairs:
        errors = np.stack([joint_mae(g.positions, n.positions) for g, n in pairs])  # (P, J)
        report.metrics["joint mae (units)"] = {"generated": Stat.of(errors.mean(1).tolist())}
        report.clips["joint mae (units)"] = {
            g.name: float(e) for (g, _), e in zip(pairs, errors.mean(1), strict=True)
        }
        report.per_joint["joint mae (units)"] = dict(
            zip(natural[0].joints, errors.mean(0).tolist(), strict=True)
        )
    if protocol == "genea2022" and pairs:
        per_pair, joined = cca_scores([(g.positions, n.positions) for g, n in pairs])
        report.metrics["cca"] = {"generated": Stat.of(per_pair)}
        report.clips["cca"] = dict(zip([g.name for g, _ in pairs], per_pair, strict=False))
        report.metrics["cca (global)"] = {"generated": Stat(joined, math.nan, 1)}
    report.settings["paired clips"] = len(pairs)
    return report


def _genea2022_distances(
    report: EvaluationReport, positions: dict[str, list[NDArray[np.float64]]]
) -> None:
    """Velocity and acceleration Hellinger rows (calc_histogram.py, hellinger_distance.py)."""
    for order, name in ((1, "hellinger (speed)"), (2, "hellinger (acceleration)")):
        gen, edges = pooled_histogram(positions["generated"], order)
        nat, _ = pooled_histogram(positions["natural"], order)
        report.metrics[name] = {"generated": Stat(script_hellinger(gen, nat), math.nan, 1)}
        if order == 1:
            report.histograms = {
                "edges": edges.tolist(),
                "generated": (gen / max(gen.sum(), 1)).tolist(),
                "natural": (nat / max(nat.sum(), 1)).tolist(),
            }


def fgd_provenance(path: str | PathLike[str], model: FGDModel) -> dict[str, Any]:
    """What a report says of an FGD model: its file and hash, network, and training data."""
    return {
        "file": str(path),
        "sha256": file_digest(path),
        "network": model.network.name,
        "window": model.window,
        "protocol": model.protocol,
        "trained_on": model.trained_on,
    }


def evaluate_folders(
    generated: str | PathLike[str],
    natural: str | PathLike[str],
    audio: str | PathLike[str] | None = None,
    fgd: str | PathLike[str] | Sequence[str | PathLike[str]] = (),
    joints: str | Sequence[str] | None = None,
    progress: bool = False,
    protocol: str = "default",
    **options: Any,
) -> EvaluationReport:
    """Reads ``generated/*.bvh`` and ``natural/*.bvh`` (and ``audio/<stem>.wav``) and scores them.

    Args:
        generated: Folder of generated BVH.
        natural: Folder of natural BVH.
        audio: Folder of the speech, for beat consistency.
        fgd: FGD model files (``cospeech evaluate train-fgd``); each gives one FGD row.
        joints: ``"all"``, ``"full"``, ``"upper"`` or a list of joint names (``"default"`` only).
        progress: tqdm bars while reading.
        protocol: ``"default"`` or ``"genea2022"`` (see :func:`evaluate`); it decides how the
            positions are made, too.
        **options: Passed to :func:`evaluate`.
    """
    from tqdm import tqdm

    check_protocol(protocol, joints)
    for folder in (generated, natural):
        if not Path(folder).is_dir():
            raise InputFileError("folder not found", folder)
    # The natural clips' rate is the one scored at: generated clips at another are resampled.
    nat = load_folder(natural, joints, progress, desc="read natural", protocol=protocol)
    gen = load_folder(
        generated, joints, progress, desc="read generated", protocol=protocol, fps=nat[0].fps
    )
    onsets: dict[str, NDArray[np.float64]] = {}
    if audio is not None:
        audio_dir = Path(audio)
        if not audio_dir.is_dir():
            raise InputFileError("audio folder not found", audio_dir)
        names = sorted({s.name for s in [*gen, *nat]})
        missing = [n for n in names if not (audio_dir / f"{n}.wav").is_file()]
        if len(missing) == len(names):
            raise InputFileError(
                f"no <clip>.wav for any clip (e.g. {names[0]}.wav); expected the speech of the "
                "clips by file stem",
                audio_dir,
            )
        if missing:
            warnings.warn(
                f"{audio_dir}: no audio for {len(missing)} clip(s) ({', '.join(missing[:3])}"
                f"{' ...' if len(missing) > 3 else ''}); beat consistency skips them",
                stacklevel=2,
            )
        for n in tqdm([n for n in names if n not in missing], desc="onsets", disable=not progress):
            onsets[n] = audio_onsets(audio_dir / f"{n}.wav")
    files = [fgd] if isinstance(fgd, (str, PathLike)) else list(fgd)
    loaded = [FGDModel.load(p) for p in files]
    stems = [Path(p).stem for p in files]
    # Two files of one name (run1/fgd30.pt, run2/fgd30.pt) get their hash in the label.
    labels = [
        f"{stem}@{file_digest(p)[:8]}" if stems.count(stem) > 1 else stem
        for stem, p in zip(stems, files, strict=True)
    ]
    models = list(zip(labels, loaded, strict=True))
    report = evaluate(
        gen,
        nat,
        onsets or None,
        models,
        protocol=protocol,
        folders=(str(generated), str(natural)),
        **options,
    )
    report.settings.update(
        generated=str(generated),
        natural=str(natural),
        audio=None if audio is None else str(audio),
        fgd=[fgd_provenance(p, m) for p, m in zip(files, loaded, strict=True)],
        clips={"generated": len(gen), "natural": len(nat)},
    )
    return report
