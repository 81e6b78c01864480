"""Extractors in order -> one float32 matrix with named column slices, and its statistics."""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from typing import Any

import numpy as np
from numpy.typing import NDArray
from typing_extensions import final

from cospeech.config import class_spec, instantiate, load_config, recipe_section, to_container
from cospeech.data.clip import Clip
from cospeech.errors import ConfigError
from cospeech.features.base import FEATURES, FeatureError, FeatureExtractor
from cospeech.parts import part_spec

__all__ = ["FeatureMatrix", "FeaturePipeline", "FeatureStats", "build_extractor"]


@dataclass
class FeatureMatrix:
    """Features of one clip.

    Args:
        values: ``(frames, channels)`` float32, not normalised.
        slices: Group name -> its columns (``{"mel": slice(0, 64), ...}``).
    """

    values: NDArray[np.float32]
    slices: dict[str, slice]

    def __getitem__(self, group: str) -> NDArray[np.float32]:
        return self.values[:, self.slices[group]]


@dataclass
class FeatureStats:
    """Per-column mean and standard deviation of the training set (as the seed: std + 1e-5).

    Columns of groups that are not normalised (flags, one-hot) have mean 0 and std 1.
    """

    mean: NDArray[np.float64]
    std: NDArray[np.float64]

    def normalize(self, values: NDArray[np.floating]) -> NDArray[np.float32]:
        """``(values - mean) / std`` as float32."""
        return ((np.asarray(values, dtype=np.float64) - self.mean) / self.std).astype(np.float32)

    def to_dict(self) -> dict[str, list[float]]:
        """Plain lists (checkpoint-safe)."""
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Sequence[float]]) -> FeatureStats:
        """Inverse of :meth:`to_dict`."""
        return cls(
            np.asarray(data["mean"], dtype=np.float64), np.asarray(data["std"], dtype=np.float64)
        )


def build_extractor(spec: Any, field: str, **overrides: Any) -> FeatureExtractor:
    """The extractor of a ``{class_path, init_args}`` spec, given the ``overrides`` it takes.

    Args:
        spec: The spec (or a registered name).
        field: Where it sits in the recipe, for messages.
        overrides: Arguments added to ``init_args`` when the class takes them and they are not
            None (e.g. ``word_vectors=path``).
    """
    class_path, init_args = class_spec(spec, field)
    accepted = inspect.signature(FEATURES.get(class_path)).parameters
    extra = {key: v for key, v in overrides.items() if key in accepted and v is not None}
    extractor = instantiate(spec, FEATURES, field=field, **extra)
    # The spec it records is the one given: an override (a word vectors file) is named beside
    # specs (a cache's manifest, a checkpoint's bundle), not in them.
    for key in extra.keys() - init_args.keys():
        extractor.record_argument(key, accepted[key].default)
    return extractor


# final: LightningCLI then takes its arguments as a group (data.features.extractors), with no
# class_path of its own. typing_extensions' decorator marks the class on Python 3.10 as well.
@final
class FeaturePipeline:
    """Runs extractors in order and concatenates their columns.

    Args:
        extractors: The extractors; each group name must be distinct.
        zero: Groups whose columns are set to 0 (the seed's released GENEA 2022 scripts zero
            ``mfcc`` and ``prosody`` at train and test time; the paper, and the preset, use them).
    """

    def __init__(self, extractors: Sequence[FeatureExtractor], zero: Sequence[str] = ()) -> None:
        groups = [e.group for e in extractors]
        if len(set(groups)) != len(groups):
            raise ConfigError(f"feature groups must be distinct, got {groups}")
        unknown = set(zero) - set(groups)
        if unknown:
            raise ConfigError(f"features.zero names groups the pipeline lacks: {sorted(unknown)}")
        self.extractors = list(extractors)
        self.zero = list(zero)
        self.slices: dict[str, slice] = {}
        start = 0
        for e in self.extractors:
            self.slices[e.group] = slice(start, start + e.dim)
            start += e.dim
        self.dim = start

    def spec(self) -> dict[str, Any]:
        """The plain-data spec ``{extractors, zero}`` that rebuilds it (:meth:`from_config`)."""
        return {"extractors": [part_spec(e) for e in self.extractors], "zero": list(self.zero)}

    @property
    def absent_word_vectors(self) -> int:
        """Columns that take word vectors but have none loaded, so are all zero."""
        return sum(e.absent_word_vectors for e in self.extractors)

    @property
    def reads_transcript(self) -> bool:
        """Whether any extractor reads the clips' transcripts."""
        return any(e.reads_transcript for e in self.extractors)

    @property
    def names(self) -> list[str]:
        """Name of every column."""
        return [n for e in self.extractors for n in e.names]

    @classmethod
    def from_config(cls, config: Any, **overrides: Any) -> FeaturePipeline:
        """Builds from a recipe's ``features`` section.

        ``{extractors: [{class_path, init_args}, ...], zero: [...]}``; ``overrides`` are added to
        the ``init_args`` of every extractor that takes them (e.g. ``word_vectors=path``).
        """
        config = to_container(config)
        if not isinstance(config, dict) or not isinstance(config.get("extractors"), list):
            raise ConfigError("features: expected a mapping with an 'extractors' list")
        extractors = [
            build_extractor(spec, f"features.extractors[{k}]", **overrides)
            for k, spec in enumerate(config["extractors"])
        ]
        zero = config.get("zero") or []
        if not isinstance(zero, list) or not all(isinstance(g, str) for g in zero):
            raise ConfigError(f"features.zero: expected a list of group names, got {zero!r}")
        return cls(extractors, zero=zero)

    @classmethod
    def from_recipe(
        cls, name_or_path: str | PathLike[str], word_vectors: str | PathLike[str] | None = None
    ) -> FeaturePipeline:
        """The pipeline of a recipe (packaged name or YAML path), with its word vectors file."""
        return cls.from_config(
            recipe_section(load_config(name_or_path), "features"), word_vectors=word_vectors
        )

    def extract(self, clip: Clip) -> FeatureMatrix:
        """All features of ``clip``: ``(clip.n_frames, dim)`` float32, not normalised."""
        n = clip.n_frames
        if n < 1:
            raise FeatureError(
                f"clip {clip.name!r} is too short for one frame ({clip.duration:.3f} s)"
            )
        values = np.concatenate([e(clip) for e in self.extractors], axis=1)
        for group in self.zero:
            values[:, self.slices[group]] = 0.0
        return FeatureMatrix(values, dict(self.slices))

    def fit_stats(self, matrices: Sequence[NDArray[np.floating]]) -> FeatureStats:
        """Training-set statistics over all frames of ``matrices`` (normalised groups only)."""
        if not matrices:
            raise FeatureError("statistics need at least one clip")
        data = np.concatenate([np.asarray(m, dtype=np.float64) for m in matrices])
        mean, std = data.mean(axis=0), data.std(axis=0) + 1e-5
        for e in self.extractors:
            if not e.normalize or e.group in self.zero:
                mean[self.slices[e.group]] = 0.0
                std[self.slices[e.group]] = 1.0
        return FeatureStats(mean, std)

    def __repr__(self) -> str:
        parts = ", ".join(f"{g}={s.stop - s.start}" for g, s in self.slices.items())
        return f"FeaturePipeline({parts}; {self.dim} columns)"
