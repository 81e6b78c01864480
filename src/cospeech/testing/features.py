"""The contract of a feature extractor (:class:`cospeech.features.FeatureExtractor`)."""

from __future__ import annotations

import numpy as np

from cospeech.features import FEATURES, FeatureExtractor
from cospeech.testing.examples import example, expect, sample_clip, spec_round_trip

__all__ = ["check_extractor"]


def check_extractor(part: type[FeatureExtractor] | FeatureExtractor) -> None:
    """Checks an extractor on synthetic clips of three lengths.

    The clips have a transcript, a speaker, motion and an interlocutor's clip, so that any
    extractor finds what it reads.

    - ``(n_frames, dim)`` float32 at the clip's frame rate, finite, deterministic;
    - ``dim`` distinct column names;
    - its spec rebuilds it.

    Args:
        part: The class (built with its :meth:`~cospeech.parts.Part.example_args`) or one.

    Raises:
        ContractError: Naming the rule it breaks.
    """
    extractor = example(part)
    name = type(extractor).__name__
    for seconds in (1.7, 2.0, 3.37):
        clip = sample_clip(seconds)
        values = extractor(clip)
        expect(values.dtype == np.float32, f"{name}: values are {values.dtype}, not float32")
        expect(
            values.shape == (clip.n_frames, extractor.dim),
            f"{name}: {values.shape} for a {seconds}-s clip; expected ({clip.n_frames}, "
            f"{extractor.dim})",
        )
        expect(bool(np.isfinite(values).all()), f"{name}: values not finite")
        expect(np.array_equal(extractor(clip), values), f"{name}: not deterministic")
    names = extractor.names
    expect(
        len(names) == extractor.dim == len(set(names)),
        f"{name}: {len(names)} names ({len(set(names))} distinct) for {extractor.dim} columns",
    )
    spec_round_trip(extractor, FEATURES)
