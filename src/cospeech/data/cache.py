"""``cospeech preprocess``: a dataset -> a cache of per-clip feature and motion matrices.

Layout of a cache folder::

    manifest.json          spec (features, representation), its hash, column names and slices,
                           normalisation statistics, representation state, clip list, problems,
                           absent_word_vectors (text columns left zero for want of vectors)
    <split>/<name>.npz     features (frames, D) float32, motion (frames, C) float32 when the
                           clip has motion, speaker, spec hash

Every file is written to a temporary name and renamed, so an interrupted run leaves no broken
file; a rerun skips clips already cached with the same spec and finishes the rest. Clips that
cannot be processed are listed in the summary instead of stopping the run.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import sys
import traceback
import warnings
import zipfile
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cospeech.atomic import TEMPORARY_GLOB, atomic_path
from cospeech.config import instantiate, load_config, recipe_section
from cospeech.data.clip import (
    FPS,
    SAMPLE_RATE,
    audio_sample_rate,
    check_model_rate,
    check_sample_rate,
)
from cospeech.data.genea2022 import ClipEntry
from cospeech.data.genea2023 import open_dataset
from cospeech.data.representation import fit_on_first
from cospeech.errors import ConfigError, CospeechError, InputFileError, Terminated
from cospeech.features.audio import preload_librosa
from cospeech.features.pipeline import FeaturePipeline, FeatureStats
from cospeech.features.text import NoTranscriptWarning
from cospeech.motion import REPRESENTATIONS, MotionRepresentation
from cospeech.parts import part_spec
from cospeech.registry import registered_only

if TYPE_CHECKING:
    from cospeech.transcribe import Transcriber

__all__ = [
    "CACHE_VERSION",
    "PreprocessSummary",
    "canonical_features",
    "canonical_representation",
    "check_cache_spec",
    "load_manifest",
    "preprocess",
    "read_cached_clip",
    "recipe_fps",
    "recipe_sample_rate",
    "recipe_speakers",
    "warn_no_word_vectors",
]

CACHE_VERSION = 1
MANIFEST = "manifest.json"


@dataclass
class PreprocessSummary:
    """What a preprocessing run did.

    Args:
        written: Clips written by this run.
        up_to_date: Clips already cached with the same spec.
        problems: A line for each problem of the dataset (missing files, unreadable metadata).
        no_transcript: One line on the clips without a transcript, when the features read
            transcripts (None when all have one, or the features read none).
        transcribed: One line on the clips given a transcript from their audio, or None.
        failed: A line for each clip that could not be processed.
        fps: The model's frame rate, which the cached motion is at.
        resampled: Source frame rate -> clips whose motion was resampled from it to ``fps``.
        sample_rate: The audio rate the features were computed at.
        audio_resampled: Source audio rate -> clips whose audio was resampled from it.
        rebuilt: Why clips cached before were processed again (another spec), or None.
    """

    written: int = 0
    up_to_date: int = 0
    problems: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    fps: float = FPS
    resampled: dict[float, int] = field(default_factory=dict)
    sample_rate: int = SAMPLE_RATE
    audio_resampled: dict[int, int] = field(default_factory=dict)
    rebuilt: str | None = None
    no_transcript: str | None = None
    transcribed: str | None = None

    @property
    def usable(self) -> int:
        """Clips the cache holds after the run."""
        return self.written + self.up_to_date

    def __str__(self) -> str:
        lines = [f"{self.written} clip(s) written, {self.up_to_date} already up to date"]
        if self.rebuilt:
            lines.append(f"rebuilt: {self.rebuilt}")
        if self.resampled:
            rates = ", ".join(
                f"{n} clip(s) at {rate:g} fps" for rate, n in sorted(self.resampled.items())
            )
            lines.append(f"motion resampled to the model's {self.fps:g} fps: {rates}")
        if self.audio_resampled:
            rates = ", ".join(
                f"{n} clip(s) at {rate} Hz" for rate, n in sorted(self.audio_resampled.items())
            )
            lines.append(f"audio resampled to the recipe's {self.sample_rate} Hz: {rates}")
        if self.failed:
            lines.append(f"{len(self.failed)} clip(s) failed:")
            lines += [f"  {f}" for f in self.failed]
        if self.no_transcript:
            lines.append(self.no_transcript)
        if self.transcribed:
            lines.append(self.transcribed)
        if self.problems:
            lines.append(f"{len(self.problems)} problem(s) in the dataset:")
            lines += [f"  {p}" for p in self.problems]
        return "\n".join(lines)


def canonical_features(spec: Any) -> dict[str, Any]:
    """A features spec with every argument stated (defaults included) and classes by alias.

    Two specs that build the same pipeline give equal canonical specs, however they were
    written (alias or dotted path, defaults left out or not).
    """
    return FeaturePipeline.from_config(spec).spec()


def canonical_representation(spec: Any) -> dict[str, Any]:
    """A representation spec with every argument stated and its class by alias."""
    return part_spec(instantiate(spec, REPRESENTATIONS, field="representation"))


def check_cache_spec(
    manifest: dict[str, Any],
    features: Any,
    representation: Any,
    cache: str | PathLike[str],
    fps: float | None = None,
    sample_rate: int | None = None,
) -> None:
    """Refuses a cache preprocessed with other features, representation or rates.

    Args:
        manifest: The cache's manifest.
        features: The recipe's features spec, or None (not checked).
        representation: The recipe's representation spec, or None (not checked).
        cache: The cache folder, for the message.
        fps: The recipe's frame rate (``data.fps``), or None (not checked).
        sample_rate: The recipe's audio rate (``data.sample_rate``), or None (not checked).

    Raises:
        ConfigError: Naming the first field where the cache and the recipe differ, and both
            values.
    """
    cached = manifest["spec"]
    if fps is not None and float(cached.get("fps", FPS)) != float(fps):
        raise ConfigError(
            f"{cache}: the cache was preprocessed at {cached.get('fps', FPS):g} fps but the "
            f"recipe's data.fps is {fps:g}. Preprocess it again with this recipe, or use a "
            "recipe that matches the cache"
        )
    cached_rate = int(cached.get("sample_rate", SAMPLE_RATE))
    if sample_rate is not None and cached_rate != sample_rate:
        raise ConfigError(
            f"{cache}: the cache's features were computed from {cached_rate} Hz audio but the "
            f"recipe's data.sample_rate is {sample_rate}. Preprocess it again with this recipe, "
            "or use a recipe that matches the cache"
        )
    with registered_only():  # the manifest is a file: it names registered parts only
        for name, given, canonical in (
            ("features", features, canonical_features),
            ("representation", representation, canonical_representation),
        ):
            if given is None:
                continue
            ours, theirs = canonical(given), canonical(cached[name])
            where = _first_difference(theirs, ours, f"data.{name}")
            if where is not None:
                field, was, wanted = where
                raise ConfigError(
                    f"{cache}: the cache was preprocessed with other {name} than the recipe's: "
                    f"{field} is {was!r} in the cache but {wanted!r} in the recipe. Preprocess "
                    "it again with this recipe (give data.root, or run `cospeech preprocess "
                    "--recipe ...`), or use a recipe that matches the cache"
                )


def _first_difference(a: Any, b: Any, path: str) -> tuple[str, Any, Any] | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted({*a, *b}):
            found = _first_difference(a.get(key), b.get(key), f"{path}.{key}")
            if found is not None:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            found = _first_difference(x, y, f"{path}[{k}]")
            if found is not None:
                return found
        return None
    return None if a == b else (path, a, b)


def warn_no_word_vectors(columns: int, where: str) -> None:
    """Warns when ``columns`` word-vector columns of the features will all be zero."""
    if columns:
        warnings.warn(
            f"{where}: no word vectors: the {columns} text columns of the features will all be "
            "zero. Give the fastText file (--word-vectors, or data.word_vectors in a recipe) "
            "for the model's text input",
            stacklevel=3,
        )


def _optional(recipe: Any, name: str, default: Any) -> Any:
    try:
        return recipe_section(recipe, name)
    except ConfigError:
        return default


def recipe_sample_rate(recipe: Any) -> int:
    """The audio rate a recipe's features are computed at (``data.sample_rate``), checked.

    44100 (GENEA's audio) when the recipe sets none; BEAT2's recipes set 24000.
    """
    return check_sample_rate(_optional(recipe, "sample_rate", SAMPLE_RATE))


def recipe_fps(recipe: Any) -> float:
    """The model's frame rate a recipe sets (``data.fps``), checked; 30 when it sets none."""
    fps = _optional(recipe, "fps", None)
    return FPS if fps is None else check_model_rate(fps, recipe_sample_rate(recipe))


def recipe_speakers(recipe: Any) -> list[int] | None:
    """The speaker ids (from 1) a recipe trains on (``data.speakers``), or None for all.

    Raises:
        ConfigError: Not a non-empty list of whole numbers from 1.
    """
    speakers = _optional(recipe, "speakers", None)
    if speakers is None:
        return None
    ok = (
        isinstance(speakers, list)
        and speakers
        and all(isinstance(s, int) and not isinstance(s, bool) and s >= 1 for s in speakers)
    )
    if not ok:
        raise ConfigError(
            f"data.speakers: expected a list of speaker ids from 1 (e.g. [2]), got {speakers!r}"
        )
    return sorted(set(speakers))


def _spec(recipe: Any, word_vectors: str | PathLike[str] | None) -> dict[str, Any]:
    fps = recipe_fps(recipe)
    sample_rate = recipe_sample_rate(recipe)
    speakers = recipe_speakers(recipe)
    features = canonical_features(recipe_section(recipe, "features"))
    representation = canonical_representation(recipe_section(recipe, "representation"))
    wv = None
    if word_vectors is not None:
        if not Path(word_vectors).is_file():
            raise InputFileError("word vector file not found", word_vectors)
        stat = Path(word_vectors).stat()
        wv = {"name": Path(word_vectors).name, "size": stat.st_size, "mtime": int(stat.st_mtime)}
    spec = {
        "version": CACHE_VERSION,
        "sample_rate": sample_rate,
        "fps": fps,
        "features": features,
        "representation": representation,
        "word_vectors": wv,
    }
    if speakers is not None:  # only then: the caches of all speakers keep their keys
        spec["speakers"] = speakers
    return spec


def default_cache(root: Path, recipe: Any) -> Path:
    """``<root>/.cospeech_cache/<key>``: a cache folder per features, representation and rate.

    The key hashes the canonical spec without the word vectors (a new vector file rebuilds the
    same folder, saying so).
    """
    spec = _spec(recipe, None)
    return root / ".cospeech_cache" / _hash(spec)[:12]


def _hash(spec: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


# One pipeline and representation per worker process, built once.
_WORKER: dict[str, Any] = {}


def _init_worker(
    spec: dict[str, Any], word_vectors: str | None, rep_state: dict[str, Any] | None
) -> None:
    _WORKER["pipeline"] = FeaturePipeline.from_config(spec["features"], word_vectors=word_vectors)
    representation = instantiate(spec["representation"], REPRESENTATIONS, field="representation")
    if rep_state is not None:
        representation.load_state_dict(rep_state)
    _WORKER["representation"] = representation
    _WORKER["hash"] = _hash(spec)


Outcome = tuple[str, "str | None", "float | None", "int | None"]


def _process(
    entry: ClipEntry, out: Path, max_mismatch: float, fps: float, sample_rate: int
) -> Outcome:
    """Processes one clip into ``out``.

    Returns:
        The clip's label, an error message or None, the rate its motion was resampled from
        (None when it was at ``fps``, or has none) and the rate its audio was resampled from
        (None when it was at ``sample_rate``).
    """
    label = f"{entry.split}/{entry.name}"
    try:
        pipeline: FeaturePipeline = _WORKER["pipeline"]
        representation: MotionRepresentation = _WORKER["representation"]
        with warnings.catch_warnings():  # the summary counts them instead
            warnings.filterwarnings("ignore", message=r"audio resampled from \d+ Hz")
            clip = entry.load(sample_rate, motion=True, fps=fps)
        audio_rate = audio_sample_rate(entry.wav)
        arrays: dict[str, NDArray[Any]] = {}
        if clip.motion is not None:
            audio_seconds, motion_seconds = clip.duration, clip.motion.duration
            if abs(audio_seconds - motion_seconds) > max_mismatch:
                return (
                    label,
                    f"audio is {audio_seconds:.2f} s but motion {motion_seconds:.2f} s "
                    f"(more than {max_mismatch} s apart)",
                    None,
                    None,
                )
        with warnings.catch_warnings():  # the summary counts clips without a transcript
            warnings.simplefilter("ignore", NoTranscriptWarning)
            matrix = pipeline.extract(clip)
        arrays["features"] = matrix.values
        if clip.motion is not None:
            motion = representation.encode(clip.motion)[: clip.n_frames]
            arrays["motion"] = motion.astype(np.float32)
            arrays["channel_sum"] = clip.motion.channels.sum(axis=0)
            arrays["channel_count"] = np.array(clip.motion.n_frames)
        arrays["speaker"] = np.array(entry.speaker)
        arrays["spec_hash"] = np.array(_WORKER["hash"])
        arrays["transcript"] = np.array("" if entry.tsv is None else str(entry.tsv))
        _save_npz(out, arrays)
        return label, None, clip.source_fps, None if audio_rate == sample_rate else audio_rate
    except CospeechError as exc:
        return label, str(exc), None, None
    except Exception as exc:  # a clip must not stop the run; keep the cause for the summary
        tail = traceback.format_exception_only(type(exc), exc)[-1].strip()
        return label, f"unexpected error: {tail}", None, None


def _save_npz(path: Path, arrays: dict[str, NDArray[Any]]) -> None:
    """An ``.npz`` as ``np.savez_compressed`` writes it, at zlib's fastest level.

    numpy's own takes the default level, which was a fifth of a BEAT2 recording's preprocessing
    for files a tenth larger at level 1.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    with (
        atomic_path(path) as tmp,
        zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as archive,
    ):
        for key, value in arrays.items():
            with archive.open(f"{key}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


def _write_json(path: Path, data: dict[str, Any]) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=1), encoding="utf-8")


def read_cached_clip(path: Path) -> dict[str, NDArray[Any]]:
    """A cached clip's arrays, read without pickles: ``features`` and ``motion`` checked 2-d.

    Raises:
        InputFileError: If the file is damaged, holds pickled objects, or its arrays are not
            what ``preprocess`` writes; it names the file and says to preprocess again.
    """
    again = "delete it and run `cospeech preprocess` again"
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except ValueError as exc:
        pickled = "allow_pickle" in str(exc)
        what = "holds pickled objects; caches hold plain arrays only" if pickled else str(exc)
        raise InputFileError(f"not a cospeech cache file ({what}); {again}", path) from exc
    except (OSError, EOFError, KeyError, zipfile.BadZipFile) as exc:  # cut short, damaged
        raise InputFileError(f"not a readable cache file ({exc}); {again}", path) from exc
    for key in ("features", "motion"):
        value = arrays.get(key)
        if key == "features" and value is None:
            raise InputFileError(f"no 'features' array; {again}", path)
        if value is not None and (value.ndim != 2 or value.dtype.kind != "f"):
            raise InputFileError(
                f"'{key}' is {value.dtype} of shape {value.shape}, expected a 2-d float array; "
                f"{again}",
                path,
            )
    return arrays


def _cached_hash(path: Path, key: str = "spec_hash") -> str | None:
    try:
        with np.load(path, allow_pickle=False) as data:
            return str(data[key])
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
        return None


def _cached_transcript(path: Path) -> str | None:
    """The transcript file a cached clip's features were made from ("" for none)."""
    return _cached_hash(path, "transcript")


#: The cache's folder of transcripts made by ``preprocess(transcribe=...)``.
TRANSCRIPTS = "transcripts"


def _kept_transcript(entry: ClipEntry, cache: Path) -> ClipEntry:
    """The entry with the transcript an earlier run made for it, when it has none of its own."""
    made = cache / TRANSCRIPTS / entry.split / f"{entry.name}.tsv"
    return dataclasses.replace(entry, tsv=made) if entry.tsv is None and made.is_file() else entry


def _transcribed(
    entries: list[ClipEntry], cache: Path, backend: str | Transcriber, progress: bool
) -> list[ClipEntry]:
    """Entries without a transcript given one made from their audio (kept in the cache)."""
    from cospeech.inference import GenerationInput
    from cospeech.transcribe import load_transcriber, transcribe_inputs

    todo = [k for k, e in enumerate(entries) if e.tsv is None]
    items = [
        GenerationInput(entries[k].wav, name=f"{entries[k].split}/{entries[k].name}") for k in todo
    ]
    done = transcribe_inputs(
        items,
        load_transcriber(backend),
        lambda item: cache / TRANSCRIPTS / f"{item.label}.tsv",
        reuse=True,
        progress=progress,
        make_folders=True,
    )
    out = list(entries)
    for k, item in zip(todo, done, strict=True):
        out[k] = dataclasses.replace(entries[k], tsv=Path(item.tsv))  # type: ignore[arg-type]
    return out


def preprocess(
    root: str | PathLike[str],
    cache: str | PathLike[str],
    recipe: str | PathLike[str] | dict[str, Any] = "genea2022_fsh",
    word_vectors: str | PathLike[str] | None = None,
    splits: Sequence[str] | None = None,
    train_splits: Sequence[str] = ("trn",),
    workers: int | None = None,
    max_mismatch: float = 1.0,
    progress: bool = True,
    smplx_model: str | PathLike[str] | None = None,
    transcribe: str | Transcriber | None = None,
) -> PreprocessSummary:
    """Builds (or completes) the cache of a GENEA 2022- or 2023-layout dataset (``open_dataset``).

    Args:
        root: The dataset root.
        cache: The cache folder (created).
        recipe: Recipe name, YAML path or mapping with ``features`` and ``representation``
            sections (under ``data``, or at the top level).
        word_vectors: The ``.vec``/``.bin`` file for the transcript features.
        splits: Splits to process (default: all with metadata).
        train_splits: Splits the normalisation statistics and fitted pose come from.
        workers: Worker processes (default: up to 4, one per core); 0 runs in this process.
        max_mismatch: Largest difference of audio and motion length, seconds, before a clip is
            reported as bad (within it both are cropped to the shorter).
        progress: Show a progress bar.
        smplx_model: The SMPL-X model file of an SMPL-X dataset (BEAT2), for its skeleton's
            offsets; without it they are unknown (rotations need none).
        transcribe: For clips without a transcript, when the features read one: a backend
            (:mod:`cospeech.transcribe`) whose transcripts are written to
            ``<cache>/transcripts/<split>/<name>.tsv``, kept, and used (later runs use those
            already there without being asked).
    """
    from tqdm import tqdm

    config = load_config(recipe)
    spec = _spec(config, word_vectors)
    spec_hash = _hash(spec)
    wv = None if word_vectors is None else str(word_vectors)
    # Build the parts here first, so a bad recipe fails now with its message, not inside each
    # worker process (where a failing initializer only breaks the pool); an in-process run then
    # uses them as they are.
    _init_worker(spec, wv, None)
    warn_no_word_vectors(_WORKER["pipeline"].absent_word_vectors, f"preprocess {root}")
    speaker_counts = [
        e.get("init_args", {}).get("n_speakers")
        for e in spec["features"].get("extractors", [])
        if isinstance(e, dict) and e.get("class_path") == "speaker"
    ]
    n_speakers = speaker_counts[0] if speaker_counts else None
    dataset = open_dataset(root, n_speakers, smplx_model)
    cache = Path(cache)
    fps, rate = float(spec["fps"]), int(spec["sample_rate"])
    summary = PreprocessSummary(fps=fps, sample_rate=rate)
    entries: list[ClipEntry] = []
    for split in splits or dataset.splits():
        found, problems = dataset.entries(split)
        entries += found
        summary.problems += problems
    if "speakers" in spec:
        entries = _of_speakers(entries, spec["speakers"], root)
    if not entries:
        raise ConfigError(
            f"{root}: no clips found (expected GENEA 2022's <split>/wav/*.wav with "
            "<split>_metadata.csv, GENEA 2023's <split>/main-agent/wav/*.wav, or a plain "
            "folder of name.wav + name.bvh)"
        )
    entries = [_kept_transcript(e, cache) for e in entries]  # made by an earlier run
    untimed = [f"{e.split}/{e.name}" for e in entries if e.tsv is None]
    if _WORKER["pipeline"].reads_transcript and transcribe is None and untimed:
        summary.no_transcript = (
            f"{len(untimed)} of {len(entries)} clip(s) have no transcript (the first: "
            f"{untimed[0]}): their word features are zero and silence comes from the audio"
        )

    # The representation is fitted on the skeleton of the first clip whose motion reads.
    rep_state = None
    fitted = fit_on_first(spec["representation"], entries)
    if fitted is not None:
        _WORKER["representation"] = fitted[0]
        rep_state = fitted[0].state_dict()
    listed = {e.split for e in entries}
    for split in train_splits:
        if split in listed and not any(e.bvh is not None for e in entries if e.split == split):
            summary.problems.append(
                f"{split}: no clip has motion (no .bvh beside its .wav files); training on this "
                "split needs motion"
            )
    # Made only now: a recipe that does not fit the data leaves no cache folder behind.
    cache.mkdir(parents=True, exist_ok=True)
    for stale in cache.rglob(TEMPORARY_GLOB):  # left by a killed run
        stale.unlink(missing_ok=True)
    if transcribe is not None and _WORKER["pipeline"].reads_transcript and untimed:
        entries = _transcribed(entries, cache, transcribe, progress)
        summary.transcribed = (
            f"{len(untimed)} clip(s) without a transcript transcribed into {cache / TRANSCRIPTS}"
        )
    made = {  # clips whose features may have been cached before their transcript was made
        f"{e.split}/{e.name}"
        for e in entries
        if e.tsv is not None and cache / TRANSCRIPTS in Path(e.tsv).parents
    }

    todo = []
    outdated = 0
    for entry in entries:
        out = cache / entry.split / f"{entry.name}.npz"
        fresh = out.is_file() and _cached_hash(out) == spec_hash
        if fresh and f"{entry.split}/{entry.name}" in made:  # cached before its transcript?
            fresh = _cached_transcript(out) == str(entry.tsv)
        if fresh:
            summary.up_to_date += 1
        else:
            todo.append((entry, out))
            outdated += out.is_file()
    if outdated:
        summary.rebuilt = f"{outdated} cached clip(s) {_rebuild_reason(cache, spec)}"
        print(f"preprocess {cache}: rebuilding {summary.rebuilt}", file=sys.stderr)
    bar = tqdm(total=len(todo), desc="preprocess", unit="clip", disable=not progress or not todo)
    try:
        if workers == 0 or len(todo) <= 1:
            results = (_process(e, out, max_mismatch, fps, rate) for e, out in todo)
            for outcome in results:
                _record(summary, *outcome)
                bar.update()
        else:
            n = workers or min(4, os.cpu_count() or 1)
            preload_librosa()
            pool = ProcessPoolExecutor(n, initializer=_init_worker, initargs=(spec, wv, rep_state))
            futures = [pool.submit(_process, e, out, max_mismatch, fps, rate) for e, out in todo]
            recorded = set()
            try:
                for future in as_completed(futures):
                    _record(summary, *future.result())
                    recorded.add(future)
                    bar.update()
            finally:  # stopped: queued clips are dropped; those in the workers finish, and count
                pool.shutdown(wait=True, cancel_futures=True)
                for future in futures:
                    finished = future.done() and not future.cancelled()
                    if future not in recorded and finished and future.exception() is None:
                        _record(summary, *future.result())
    except (KeyboardInterrupt, Terminated):
        bar.close()
        left = len(todo) - summary.written - len(summary.failed)
        print(
            f"preprocess stopped: {summary.written} clip(s) written to {cache}, {left} left "
            "(each clip is written whole; the same command goes on from there)",
            file=sys.stderr,
        )
        raise
    bar.close()
    _write_manifest(cache, spec, spec_hash, entries, train_splits, wv, rep_state, summary)
    return summary


def _of_speakers(entries: list[ClipEntry], speakers: list[int], root: Any) -> list[ClipEntry]:
    """The entries of the speakers with ids ``speakers`` (from 1); none is a ConfigError."""
    chosen = [e for e in entries if e.speaker + 1 in speakers]
    if entries and not chosen:
        present = ", ".join(str(s + 1) for s in sorted({e.speaker for e in entries}))
        raise ConfigError(
            f"data.speakers {speakers}: {root} has no recording of these speakers (its "
            f"speakers: {present})"
        )
    return chosen


def _record(
    summary: PreprocessSummary,
    label: str,
    error: str | None,
    source_fps: float | None,
    audio_rate: int | None,
) -> None:
    if error is None:
        summary.written += 1
        if source_fps is not None:
            rate = round(source_fps, 3)
            summary.resampled[rate] = summary.resampled.get(rate, 0) + 1
        if audio_rate is not None:
            summary.audio_resampled[audio_rate] = summary.audio_resampled.get(audio_rate, 0) + 1
    else:
        summary.failed.append(f"{label}: {error}")


def _rebuild_reason(cache: Path, spec: dict[str, Any]) -> str:
    """Why clips cached in ``cache`` are not up to date with ``spec``: the first difference."""
    try:
        old = json.loads((cache / MANIFEST).read_text(encoding="utf-8"))["spec"]
    except (OSError, ValueError, KeyError, TypeError):
        return "were made with another spec (the cache has no readable manifest)"
    where = _first_difference(old, spec, "data") if isinstance(old, dict) else None
    if where is None:
        return "were made with another spec"
    key, was, now = where
    key = key.replace("data.version", "the cache format")
    key = key.replace("data.word_vectors", "the word vectors")
    return f"were made with {key} {was!r}, the recipe has {now!r}"


def _write_manifest(
    cache: Path,
    spec: dict[str, Any],
    spec_hash: str,
    entries: list[ClipEntry],
    train_splits: Sequence[str],
    word_vectors: str | None,
    rep_state: dict[str, Any] | None,
    summary: PreprocessSummary,
) -> None:
    pipeline = FeaturePipeline.from_config(spec["features"], word_vectors=word_vectors)
    clips: dict[str, list[dict[str, Any]]] = {}
    train: list[NDArray[np.float32]] = []
    channel_sum, channel_count = None, 0
    for entry in sorted(entries, key=lambda e: (e.split, e.name)):
        path = cache / entry.split / f"{entry.name}.npz"
        if not path.is_file() or _cached_hash(path) != spec_hash:
            continue
        data = read_cached_clip(path)
        frames = int(data["features"].shape[0])
        clips.setdefault(entry.split, []).append(
            {
                "name": entry.name,
                "frames": frames,
                "speaker": entry.speaker,
                "motion": "motion" in data,
            }
        )
        if entry.split in train_splits:
            train.append(data["features"])
            if "channel_sum" in data:
                channel_sum = data["channel_sum"] + (0 if channel_sum is None else channel_sum)
                channel_count += int(data["channel_count"])
    stats = pipeline.fit_stats(train) if train else None
    representation = None
    if rep_state is not None:
        rep = instantiate(spec["representation"], REPRESENTATIONS, field="representation")
        rep.load_state_dict(rep_state)
        if rep.fill == "mean" and channel_sum is not None and channel_count:
            rep_state = {**rep_state, "fill_channels": (channel_sum / channel_count).tolist()}
            rep.load_state_dict(rep_state)
        representation = {
            "spec": spec["representation"],
            "state": rep_state,
            "channels": rep.channel_names,
        }
    _write_json(
        cache / MANIFEST,
        {
            "version": CACHE_VERSION,
            "spec": spec,
            "spec_hash": spec_hash,
            "feature_names": pipeline.names,
            "absent_word_vectors": pipeline.absent_word_vectors,
            "slices": {g: [s.start, s.stop] for g, s in pipeline.slices.items()},
            "stats": None if stats is None else stats.to_dict(),
            "train_splits": list(train_splits),
            "word_vectors_path": None
            if word_vectors is None
            else str(Path(word_vectors).resolve()),
            "representation": representation,
            "clips": clips,
            "failed": summary.failed,
            "problems": summary.problems,
            "no_transcript": summary.no_transcript,
        },
    )


def load_manifest(cache: str | PathLike[str]) -> dict[str, Any]:
    """The manifest of a cache folder.

    Raises:
        ConfigError: If the folder has no readable manifest (run ``cospeech preprocess``).
    """
    path = Path(cache) / MANIFEST
    try:
        manifest: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError(
            f"{path}: no readable cache manifest ({exc}); run `cospeech preprocess`"
        ) from exc
    if manifest.get("version") != CACHE_VERSION:
        raise ConfigError(
            f"{path}: cache version {manifest.get('version')}, expected {CACHE_VERSION}"
        )
    return manifest


def feature_stats(manifest: dict[str, Any]) -> FeatureStats | None:
    """The normalisation statistics stored in a manifest."""
    stats = manifest.get("stats")
    return None if stats is None else FeatureStats.from_dict(stats)
