"""The interlocutor as features: any extractor over the other party's clip, and its motion.

In a dyadic recording (GENEA 2023) the main agent's :class:`~cospeech.data.clip.Clip` carries
the other party's as :attr:`~cospeech.data.clip.Clip.interlocutor`. ``interlocutor`` runs any
registered extractor on it (its audio, transcript, speaker); ``interlocutor_motion`` encodes its
motion with a motion representation. Both compose in the pipeline like any other extractor, so
any model can be conditioned on the interlocutor.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cospeech.config import instantiate
from cospeech.data.clip import Clip
from cospeech.errors import ConfigError
from cospeech.features.base import FEATURES, FeatureError, FeatureExtractor
from cospeech.motion.representations import REPRESENTATIONS, MotionRepresentation
from cospeech.parts import part_spec

__all__ = ["InterlocutorFeatures", "InterlocutorMotion"]


def _other(clip: Clip, group: str) -> Clip:
    if clip.interlocutor is None:
        raise FeatureError(
            f"clip {clip.name!r} has no interlocutor, which {group} needs: a GENEA 2023-layout "
            "dataset, or the interlocutor's files given to `cospeech generate`"
        )
    return clip.interlocutor


@FEATURES.register("interlocutor")
class InterlocutorFeatures(FeatureExtractor):
    """An extractor applied to the interlocutor's clip; its group is ``interlocutor_<group>``.

    Args:
        extractor: The extractor, or its ``{class_path, init_args}`` spec.
        word_vectors: Passed to the inner extractor when it takes it (the transcript's vectors).
    """

    @classmethod
    def example_args(cls) -> dict[str, Any]:  # noqa: D102
        return {"extractor": {"class_path": "prosody"}}

    def __init__(self, extractor: FeatureExtractor, word_vectors: str | None = None) -> None:
        given: Any = extractor  # a spec is taken too (as recipes and manifests hold it)
        if not isinstance(given, FeatureExtractor):
            from cospeech.features.pipeline import build_extractor

            extractor = build_extractor(given, "interlocutor.extractor", word_vectors=word_vectors)
        if isinstance(extractor, InterlocutorFeatures):
            raise ConfigError("interlocutor: the inner extractor cannot be another interlocutor")
        self.inner = extractor
        self.record_argument("extractor", part_spec(extractor))  # its spec, not the object
        self.group = f"interlocutor_{extractor.group}"
        self.normalize = extractor.normalize

    @property
    def dim(self) -> int:  # noqa: D102
        return self.inner.dim

    @property
    def names(self) -> list[str]:  # noqa: D102
        return [f"interlocutor_{n}" for n in self.inner.names]

    @property
    def absent_word_vectors(self) -> int:  # noqa: D102
        return self.inner.absent_word_vectors

    @property
    def reads_transcript(self) -> bool:  # noqa: D102
        return self.inner.reads_transcript

    def extract(self, clip: Clip) -> NDArray[np.floating]:  # noqa: D102
        return self.inner(_other(clip, self.group))


@FEATURES.register("interlocutor_motion")
class InterlocutorMotion(FeatureExtractor):
    """The interlocutor's motion through a motion representation (GENEA 2023 BD: 78 columns).

    The representation is fitted on each interlocutor motion's own skeleton (which fixes only
    the channel layout), so give the same spec as the recipe's ``representation`` (a YAML
    anchor saves repeating it) and its ``joints``: the column count must be known before any
    clip is read.

    Args:
        representation: A :class:`MotionRepresentation` or its spec.
    """

    @classmethod
    def example_args(cls) -> dict[str, Any]:  # noqa: D102
        joints = {"joints": ["b_root", "b_spine0", "b_r_arm"], "root": "body_world"}
        return {"representation": {"class_path": "expmap", "init_args": joints}}

    group = "interlocutor_motion"

    def __init__(self, representation: MotionRepresentation) -> None:
        given: Any = representation  # a spec is taken too
        if not isinstance(given, MotionRepresentation):
            representation = instantiate(
                given, REPRESENTATIONS, field="interlocutor_motion.representation"
            )
        if representation.joints is None:
            raise ConfigError(
                "interlocutor_motion.representation: list its joints, so the column count is "
                "known before a clip is read"
            )
        self.representation = representation
        self.record_argument("representation", part_spec(representation))
        try:
            columns = [
                n for j in representation.joints for n in representation.joint_channel_names(j)
            ]
        except Exception as exc:  # e.g. euler, whose columns come from the skeleton
            raise ConfigError(
                f"interlocutor_motion: {type(representation).__name__} names its columns only "
                f"once fitted ({exc}); use a rotation representation such as expmap"
            ) from exc
        root = representation.root
        self._names = columns + ([] if root is None else [f"{root}_{a}position" for a in "XYZ"])

    @property
    def dim(self) -> int:  # noqa: D102
        return len(self._names)

    @property
    def names(self) -> list[str]:  # noqa: D102
        return [f"interlocutor_{n}" for n in self._names]

    def extract(self, clip: Clip) -> NDArray[np.floating]:  # noqa: D102
        other = _other(clip, self.group)
        if other.motion is None:
            raise FeatureError(
                f"clip {clip.name!r}: the interlocutor has no motion, which {self.group} needs"
            )
        return self.representation.fit(other.motion).encode(other.motion)
