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
    "bundle_from_manifest",
    "bundle_pipeline",
    "bundle_representation",
]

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
    if "words" in info and "matrix" in info:
        matrix = info["matrix"]
        if not isinstance(matrix, torch.Tensor) or matrix.ndim != 2:
            raise CheckpointError("word_vectors.matrix: expected a 2-d tensor", source)
        return WordVectors(list(info["words"]), matrix.float().numpy())
    path = info.get("path")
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
    if pipeline.names != list(names):
        raise CheckpointError(
            f"the rebuilt feature pipeline has {pipeline.dim} columns but the model was trained "
            f"on {len(names)} (word vectors of another size?)",
            source,
        )
    stats = _field(bundle, "stats", source)
    if stats is None:
        raise CheckpointError("the bundle has no feature statistics", source)
    return pipeline, FeatureStats.from_dict(stats)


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
        representation.load_state_dict(info["state"])
    except CospeechError as exc:
        raise CheckpointError(f"representation: {exc}", source) from exc
    return representation
