"""The inference bundle: what a checkpoint carries besides weights to generate on its own.

A bundle is plain data (lists, numbers, strings and one optional tensor), so checkpoints load
with ``torch.load(weights_only=True)``::

    version          BUNDLE_VERSION
    fps, sample_rate the frame and audio rates features were computed at
    features         the feature pipeline spec ({extractors, zero})
    feature_names    its column names (checked when the pipeline is rebuilt)
    stats            normalisation statistics {mean, std} of the training set
    word_vectors     None, or {name, size, path} and, for vocabularies up to
                     EMBED_WORDS_MAX words, {words, matrix} embedded
    representation   {spec, state (skeleton and fill pose), channels}
    recipe           the training config (YAML text), when trained through the CLI

Parts are rebuilt inside :func:`~cospeech.registry.registered_only`: a bundle can name only
registered classes, never a module to import.
"""

from __future__ import annotations

import warnings
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import torch

from cospeech.config import instantiate
from cospeech.errors import CheckpointError, CospeechError
from cospeech.features.pipeline import FeaturePipeline, FeatureStats
from cospeech.features.word_vectors import WordVectors
from cospeech.motion import REPRESENTATIONS, MotionRepresentation
from cospeech.registry import registered_only

__all__ = [
    "BUNDLE_KEY",
    "BUNDLE_VERSION",
    "EMBED_WORDS_MAX",
    "MALFORMED",
    "bundle_from_manifest",
    "bundle_pipeline",
    "bundle_representation",
    "finite_vector",
    "malformed",
]

# What a checkpoint holding a value of the wrong kind makes the code that reads it raise.
MALFORMED = (TypeError, ValueError, LookupError, AttributeError, RuntimeError, ArithmeticError)

BUNDLE_KEY = "cospeech"
BUNDLE_VERSION = 1
# 50k x 300 float32 is 60 MB: above that (fastText's 2M words are 2.4 GB) the checkpoint keeps
# a reference to the file instead, and generation asks for it.
EMBED_WORDS_MAX = 50_000


def bundle_from_manifest(manifest: dict[str, Any]) -> dict[str, Any]:
    """The bundle of a preprocessing cache's manifest (see :mod:`cospeech.data.cache`)."""
    spec = manifest["spec"]
    word_vectors = None
    if spec.get("word_vectors") is not None:
        path = manifest.get("word_vectors_path")
        word_vectors = {**spec["word_vectors"], "path": path}
        if path is not None and Path(path).is_file():
            vectors = WordVectors.load(path)
            if len(vectors) <= EMBED_WORDS_MAX:
                word_vectors["words"] = list(vectors.words)
                word_vectors["matrix"] = torch.from_numpy(
                    np.array(vectors.matrix, dtype=np.float32)
                )
    return {
        "version": BUNDLE_VERSION,
        "fps": spec["fps"],
        "sample_rate": spec["sample_rate"],
        "features": spec["features"],
        "feature_names": manifest["feature_names"],
        "stats": manifest["stats"],
        "word_vectors": word_vectors,
        "representation": manifest["representation"],
    }


def finite_vector(
    value: Any, length: int, field: str, source: str, positive: bool = False
) -> np.ndarray:
    """``value`` (a list or tensor) as ``(length,)`` float64, checked finite (and > 0).

    Raises:
        CheckpointError: Naming ``field`` when it is not ``length`` finite numbers.
    """
    try:
        if isinstance(value, torch.Tensor):
            value = value.detach().double().numpy()
        array = np.asarray(value, dtype=np.float64)
    except MALFORMED:
        array = None
    if array is None or array.shape != (length,):
        shape = "?" if array is None else array.shape
        raise CheckpointError(
            f"{field}: expected {length} numbers, got {type(value).__name__} of shape {shape}",
            source,
        )
    if not np.isfinite(array).all() or (positive and not (array > 0).all()):
        kind = "positive finite" if positive else "finite"
        raise CheckpointError(f"{field}: expected {kind} numbers", source)
    return array


def malformed(source: str, exc: BaseException) -> CheckpointError:
    """The error for a checkpoint whose contents are of the wrong kind somewhere."""
    return CheckpointError(
        f"malformed checkpoint contents ({type(exc).__name__}: {exc}); expected a checkpoint "
        "written by `cospeech fit`",
        source,
    )


def _field(bundle: dict[str, Any], key: str, source: str) -> Any:
    if key not in bundle:
        raise CheckpointError(f"the cospeech bundle has no {key!r}", source)
    return bundle[key]


def _word_vectors(
    info: dict[str, Any] | None, given: str | PathLike[str] | None, source: str
) -> WordVectors | None:
    if given is not None:
        return WordVectors.load(given)
    if info is None:
        return None
    if not isinstance(info, dict):
        raise CheckpointError("word_vectors: expected a mapping or None", source)
    if "words" in info and "matrix" in info:
        matrix, words = info["matrix"], info["words"]
        if not isinstance(words, list) or not all(isinstance(w, str) for w in words):
            raise CheckpointError("word_vectors.words: expected a list of words", source)
        if not isinstance(matrix, torch.Tensor) or matrix.shape[:1] != (len(words),):
            raise CheckpointError(
                f"word_vectors.matrix: expected a 2-d tensor of {len(words)} rows", source
            )
        if matrix.ndim != 2 or not torch.isfinite(matrix).all():
            raise CheckpointError(
                "word_vectors.matrix: expected a 2-d tensor of finite numbers", source
            )
        return WordVectors(words, matrix.float().numpy())
    path = info.get("path")
    if path is not None and not isinstance(path, str):
        raise CheckpointError("word_vectors.path: expected a file path", source)
    if path is not None and Path(path).is_file():
        return WordVectors.load(path)
    warnings.warn(
        f"{source}: the model was trained with word vectors from {info.get('name')!r} "
        f"(not embedded, not found at {path!r}); generating with zero word vectors. "
        "Pass word_vectors= (CLI: --word-vectors) for the model's real text features.",
        stacklevel=3,
    )
    return None


def bundle_pipeline(
    bundle: dict[str, Any],
    word_vectors: str | PathLike[str] | None = None,
    source: str = "checkpoint",
) -> tuple[FeaturePipeline, FeatureStats]:
    """The feature pipeline and training statistics of a bundle.

    Args:
        bundle: The bundle.
        word_vectors: A ``.vec``/``.bin`` file replacing the bundle's (needed when the bundle
            only refers to a large file that is not at its recorded path).
        source: Where the bundle came from, for messages.

    Raises:
        CheckpointError: If the bundle is incomplete, names unregistered parts, or its columns
            differ from what the rebuilt pipeline gives.
    """
    spec = _field(bundle, "features", source)
    vectors = _word_vectors(bundle.get("word_vectors"), word_vectors, source)
    try:
        with registered_only():
            # Generation accepts clips without a speaker (zero one-hot, with a warning).
            pipeline = FeaturePipeline.from_config(
                spec, word_vectors=vectors, require_speaker=False
            )
    except CospeechError as exc:
        raise CheckpointError(f"features: {exc}", source) from exc
    names = _field(bundle, "feature_names", source)
    if not isinstance(names, list):
        raise CheckpointError("feature_names: expected a list of column names", source)
    if pipeline.names != names:
        raise CheckpointError(
            f"the rebuilt feature pipeline has {pipeline.dim} columns but the model was trained "
            f"on {len(names)} (word vectors of another size?)",
            source,
        )
    stats = _field(bundle, "stats", source)
    if not isinstance(stats, dict):
        raise CheckpointError("the bundle has no feature statistics {mean, std}", source)
    n = len(names)
    mean = finite_vector(stats.get("mean"), n, "stats.mean", source)
    std = finite_vector(stats.get("std"), n, "stats.std", source, positive=True)
    return pipeline, FeatureStats(mean, std)


def bundle_representation(
    bundle: dict[str, Any], source: str = "checkpoint"
) -> MotionRepresentation:
    """The fitted motion representation of a bundle (its skeleton included)."""
    info = _field(bundle, "representation", source)
    if not isinstance(info, dict) or "spec" not in info or "state" not in info:
        raise CheckpointError("representation: expected {spec, state, channels}", source)
    try:
        with registered_only():
            representation = instantiate(info["spec"], REPRESENTATIONS, field="representation")
        if not isinstance(info["state"], dict):
            raise CheckpointError("representation.state: expected a mapping", source)
        representation.load_state_dict(info["state"])
    except CospeechError as exc:
        raise CheckpointError(f"representation: {exc}", source) from exc
    except MALFORMED as exc:
        raise CheckpointError(f"representation.state: {type(exc).__name__}: {exc}", source) from exc
    return representation
